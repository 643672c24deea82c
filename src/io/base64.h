#pragma once
// Base64 (RFC 4648, standard alphabet, '=' padding, no line breaks) for images embedded in project files.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace fish::io {

std::string base64Encode(std::span<const std::uint8_t> bytes);
// Strict: the length must be a multiple of 4, only alphabet characters, padding only at the end and only where
// the encoder would put it (non-zero unused bits are rejected). nullopt on any violation.
std::optional<std::vector<std::uint8_t>> base64Decode(std::string_view text);

}  // namespace fish::io
