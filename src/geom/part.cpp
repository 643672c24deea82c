#include "part.h"

namespace fish {

namespace {
constexpr std::array<std::string_view, kPartCount> k_names = {"body", "dorsal", "adipose", "caudal",
                                                             "anal", "pelvic", "pectoral"};
// Chosen to be told apart on photos and from the red/blue stroke colours.
constexpr std::array<std::array<std::uint8_t, 3>, kPartCount> k_colors = {{
    {255, 214, 0},    // body: yellow
    {0, 200, 120},    // dorsal: green
    {255, 120, 200},  // adipose: pink
    {0, 220, 230},    // caudal: cyan
    {255, 140, 0},    // anal: orange
    {170, 110, 255},  // pelvic: violet
    {160, 230, 60},   // pectoral: lime
}};
}  // namespace

std::string_view partName(Part p) { return k_names[partIndex(p)]; }

std::optional<Part> parsePart(std::string_view name) {
  for (int i = 0; i < kPartCount; ++i)
    if (k_names[i] == name) return static_cast<Part>(i);
  return std::nullopt;
}

std::array<std::uint8_t, 3> partColor(Part p) { return k_colors[partIndex(p)]; }

}  // namespace fish
