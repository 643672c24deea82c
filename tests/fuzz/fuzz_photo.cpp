// libFuzzer target: photos through fish::seg::readImageHeader (our header check, which refuses huge images before
// any allocation) and fish::seg::decodePhoto (header check, then OpenCV's decoders, then RGB conversion).
// Contract checked: bad input throws fish::Error(DataErr) and nothing else; a decoded photo has the header's
// displayed size (EXIF orientation applied), 3 channels and width * height * 3 bytes, and is within kMaxPhotoPixels
// and kMaxImageSide.
#include <cstdint>
#include <span>

#include "fuzz_image_support.h"
#include "seg/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  fish::seg::ImageHeader header;
  try {
    header = fish::seg::readImageHeader(bytes, "fuzz-photo");
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
  }
  try {
    const fish::Image photo = fish::seg::decodePhoto(bytes, "fuzz-photo");
    if (photo.width != header.displayWidth() || photo.height != header.displayHeight() || photo.channels != 3 ||
        photo.pixels.size() != static_cast<std::size_t>(photo.width) * static_cast<std::size_t>(photo.height) * 3 ||
        static_cast<std::uint64_t>(photo.width) * static_cast<std::uint64_t>(photo.height) > fish::seg::kMaxPhotoPixels ||
        photo.width > fish::seg::kMaxImageSide || photo.height > fish::seg::kMaxImageSide)
      fish::fuzz::contractBroken("decodePhoto", "the decoded photo does not match its header or the limits");
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
  }
  return 0;
}
