// libFuzzer target: scribble PNGs through fish::seg::decodeScribble, asked for the displayed size the file's own
// header states (so that decoding gets past the size check; a mismatch is tested too when the header check fails).
// Contract checked: bad input throws fish::Error(DataErr) and nothing else; a decoded label map has the size asked
// for and only the three labels.
#include <cstdint>
#include <span>

#include "fuzz_image_support.h"
#include "geom/strokes.h"
#include "seg/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  int w = 16, h = 16;
  try {
    const fish::seg::ImageHeader header = fish::seg::readImageHeader(bytes, "fuzz-scribble");
    w = header.displayWidth();
    h = header.displayHeight();
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
  }
  try {
    const fish::LabelMap labels = fish::seg::decodeScribble(bytes, "fuzz-scribble", w, h);
    if (labels.width != w || labels.height != h)
      fish::fuzz::contractBroken("decodeScribble", "the label map does not have the size asked for");
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const fish::Label l = labels.at(x, y);
        if (l != fish::Label::Unmarked && l != fish::Label::Foreground && l != fish::Label::Background)
          fish::fuzz::contractBroken("decodeScribble", "a label outside the three kinds");
      }
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
  }
  return 0;
}
