#pragma once
// JSON helpers shared by the io loaders (project files, model files). Internal to fish_io: callers outside src/io
// speak fish types, not nlohmann::json.
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace fish::io::detail {

// A value from a file, quoted for a one-line message: JSON-escaped (so control characters cannot break the line)
// and cut short (a megabyte-long key must not become a megabyte-long message).
std::string quote(std::string_view s);

// Control characters (a newline in a message taken from a file or a library) become spaces.
std::string sanitizeLine(std::string s);

// nlohmann's messages start with "[json.exception.parse_error.101] "; the id means nothing to a user.
std::string stripJsonId(const char* what);

struct JsonLimits {
  std::size_t maxDepth = std::numeric_limits<std::size_t>::max();   // nesting of arrays and objects
  std::size_t maxValues = std::numeric_limits<std::size_t>::max();  // values of any kind, containers included
};

struct JsonParseError {
  std::string where;    // JSON path of the value being parsed ("parts.body.strokes[0].radius"), may be empty
  std::string message;  // one line, no library id
};

// Builds the DOM like json::parse (strict, no comments), but tracks where in the document the parser is, so that
// a syntax error (or a number too large for a double, which nlohmann reports as a parse error) says which value it
// is in. Iterative, like nlohmann's own parser, so deep nesting cannot overflow the stack here; `limits` bound what
// later, recursive consumers (tinygltf copies every "extras" recursively) can be handed. Returns false and fills
// `error` when the text is not valid JSON or exceeds a limit.
bool parseJsonTracked(std::string_view text, nlohmann::json& out, JsonParseError& error, JsonLimits limits = {});

}  // namespace fish::io::detail
