#pragma once
// Shared by the fuzz targets: the contract check on what a loader may throw, and structure-aware mutation helpers
// that keep inputs past the first integrity checks (GLB chunk lengths, PNG chunk CRCs) so that libFuzzer spends its
// time in the parsers behind them. The inputs stay plain files: a crash input reproduces with the loader alone.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <vector>

#include "geom/error.h"

extern "C" std::size_t LLVMFuzzerMutate(std::uint8_t* data, std::size_t size, std::size_t maxSize);

namespace fish::fuzz {

// A loader reports bad input as fish::Error(DataErr); any other code (or, by not catching it, any other exception
// type) is a bug: abort so that libFuzzer keeps the input.
inline void expectDataError(const Error& e) {
  if (e.code() == ExitCode::DataErr) return;
  std::fprintf(stderr, "fuzz: loader threw fish::Error with exit status %d instead of DataErr: %s\n", e.exitStatus(),
               e.what());
  std::abort();
}

[[noreturn]] inline void contractBroken(const char* what, const char* detail) {
  std::fprintf(stderr, "fuzz: %s: %s\n", what, detail);
  std::abort();
}

inline std::uint32_t readBe32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
}
inline void writeBe32(std::uint8_t* p, std::uint32_t v) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}
inline std::uint32_t readLe32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 | std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24;
}
inline void writeLe32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

// CRC-32 as in PNG (ISO 3309, reflected polynomial 0xEDB88320).
inline std::uint32_t crc32(const std::uint8_t* p, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ p[i]) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

inline constexpr std::uint8_t k_pngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

inline bool isPngAt(const std::uint8_t* data, std::size_t size, std::size_t at) {
  return at + 8 <= size && std::memcmp(data + at, k_pngSignature, 8) == 0;
}

// Rewrites the CRC of every complete chunk of the PNG that starts at `at` (up to IEND or the end of the data).
inline void fixPngCrcs(std::uint8_t* data, std::size_t size, std::size_t at) {
  std::size_t i = at + 8;
  while (i + 12 <= size) {
    const std::uint64_t len = readBe32(data + i);
    if (i + 12 + len > size) return;
    writeBe32(data + i + 8 + len, crc32(data + i + 4, static_cast<std::size_t>(len) + 4));
    if (std::memcmp(data + i + 4, "IEND", 4) == 0) return;
    i += 12 + static_cast<std::size_t>(len);
  }
}

// Every PNG embedded anywhere in the data (textures in a GLB's BIN chunk, or a whole PNG file).
inline void fixAllPngCrcs(std::uint8_t* data, std::size_t size) {
  for (std::size_t at = 0; at + 8 <= size; ++at)
    if (isPngAt(data, size, at)) fixPngCrcs(data, size, at);
}

// libFuzzer's mutation, then (most of the time) valid CRCs again, so that a mutated chunk reaches the decoder
// instead of failing libpng's CRC check; one mutation in eight keeps its broken CRCs to test that path too.
inline std::size_t mutateKeepingPngCrcs(std::uint8_t* data, std::size_t size, std::size_t maxSize, unsigned seed) {
  const std::size_t n = LLVMFuzzerMutate(data, size, maxSize);
  if (seed % 8 != 0) fixAllPngCrcs(data, n);
  return n;
}

}  // namespace fish::fuzz
