#pragma once
// The seven part kinds of the paper (Tamiya & Dobashi): the body and up to six kinds of fin.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace fish {

enum class Part : std::uint8_t { Body = 0, Dorsal, Adipose, Caudal, Anal, Pelvic, Pectoral };
inline constexpr int kPartCount = 7;
inline constexpr std::array<Part, kPartCount> kAllParts = {Part::Body,  Part::Dorsal, Part::Adipose, Part::Caudal,
                                                           Part::Anal,  Part::Pelvic, Part::Pectoral};

// Lower-case name as used on the command line and in files: "body", "dorsal", ...
std::string_view partName(Part p);
// Inverse of partName; nullopt for an unknown name (case-sensitive).
std::optional<Part> parsePart(std::string_view name);
inline int partIndex(Part p) { return static_cast<int>(p); }

// Overlay colour of a part (R, G, B), distinct for every part, none of them pure red or blue (the stroke colours).
std::array<std::uint8_t, 3> partColor(Part p);

}  // namespace fish
