#pragma once
// SHA-256 (FIPS 180-4), used to detect damaged photo data in project files. Not meant for large streams: the whole
// input is one span.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace fish::io {

using Sha256Digest = std::array<std::uint8_t, 32>;

Sha256Digest sha256(std::span<const std::uint8_t> bytes);
// Lower-case hex, 64 characters.
std::string sha256Hex(std::span<const std::uint8_t> bytes);
std::string sha256Hex(std::string_view text);

}  // namespace fish::io
