#pragma once
// The libFuzzer hooks the image targets share: OpenCV without worker threads (one core) and PNG-aware mutation.
#include <cstddef>
#include <cstdint>

#include <opencv2/core/utility.hpp>

#include "fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  cv::setNumThreads(0);
  return 0;
}

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t maxSize,
                                               unsigned seed) {
  return fish::fuzz::mutateKeepingPngCrcs(data, size, maxSize, seed);
}
