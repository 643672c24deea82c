#pragma once
// Small file helpers shared by the io sources (and usable by callers that need the same checks).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>

namespace fish::io {

// The path as UTF-8-ish text for one-line messages: control characters (a newline in a file name) become '?'.
std::string displayPath(const std::filesystem::path& path);

// True when `s` is well-formed UTF-8 (no overlong forms, surrogates or code points past U+10FFFF) without control
// characters (C0, DEL): text that can be shown on one line and written as JSON as it is.
bool isPrintableUtf8(std::string_view s);

// errno values from creating a file that mean "this place cannot take new files" (ExitCode::CantCreate, 73) rather
// than "the device failed" (IoErr, 74): EACCES, EPERM, EROFS, ENOENT, ENOTDIR, EISDIR, ENAMETOOLONG, ELOOP.
bool errnoMeansCantCreate(int err);

// Whole contents of a regular file. Throws fish::Error: NoInput when it is missing, not a regular file or
// unreadable; DataErr when it is larger than maxBytes (checked before reading, and again while reading in case the
// file grows).
// With checkPrefix, the first kPrefixBytes (or the whole file when shorter) are read first and handed to it with the
// file's size; it throws (DataErr) to refuse the file before the rest is read, so that a large file that is not
// what the caller reads (no JSON object, no GLB header) costs no more than those bytes.
inline constexpr std::size_t kPrefixBytes = 4096;
using PrefixCheck = std::function<void(std::string_view prefix, std::uint64_t fileSize)>;
std::string readFileLimited(const std::filesystem::path& path, std::uint64_t maxBytes,
                            const PrefixCheck& checkPrefix = {});

// An XDG base folder: $<xdgVariable> when it is set to an absolute path (the XDG rule: relative ones are ignored),
// else $HOME/<homeRelative> (HOME from the password database when unset). Throws fish::Error(CantCreate) naming
// both when neither can be found. The settings file, the autosave store and the model database use it.
std::filesystem::path xdgBaseFolder(const char* xdgVariable, const std::filesystem::path& homeRelative);

}  // namespace fish::io
