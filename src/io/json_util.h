#pragma once
// JSON helpers shared by the io loaders (project files, model files). Internal to fish_io: callers outside src/io
// speak fish types, not nlohmann::json.
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "geom/error.h"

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
  std::size_t byte = 0;  // bytes the parser had read when it stopped (nlohmann's position), 0 for a limit
};

// Builds the DOM like json::parse (strict, no comments), but tracks where in the document the parser is, so that
// a syntax error (or a number too large for a double, which nlohmann reports as a parse error) says which value it
// is in. Iterative, like nlohmann's own parser, so deep nesting cannot overflow the stack here; `limits` bound what
// later, recursive consumers (tinygltf copies every "extras" recursively) can be handed. Returns false and fills
// `error` when the text is not valid JSON or exceeds a limit.
bool parseJsonTracked(std::string_view text, nlohmann::json& out, JsonParseError& error, JsonLimits limits = {});

// A number for a message: NaN and infinities spelled out, others as JSON writes them.
std::string numberText(double v);

// A value from a file, described for a message: strings quoted and cut short, numbers as written, other values by
// type (an object could be megabytes long).
std::string describe(const nlohmann::json& j);

// Type-checked access to the fields of a JSON document read from a file. `where` is the JSON path of the value
// ("parts.body.strokes[2].radius"); every failure throws fish::Error(code, "<what>: <where> <problem>"), so each
// message names the file and exactly which value is wrong. The loaders of project and model files derive from it.
class JsonFields {
 public:
  JsonFields(std::string what, ExitCode code) : m_what(sanitizeLine(std::move(what))), m_code(code) {}

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const;
  // obj[key]; "<where>.<key> is missing" (just "<key>" at the top level, where `where` is empty) when absent.
  const nlohmann::json& need(const nlohmann::json& obj, const char* key, const std::string& where) const;
  void onlyKeys(const nlohmann::json& obj, std::initializer_list<std::string_view> keys,
                const std::string& where) const;
  const nlohmann::json& object(const nlohmann::json& j, const std::string& where) const;
  const nlohmann::json& array(const nlohmann::json& j, const std::string& where) const;
  bool boolean(const nlohmann::json& j, const std::string& where) const;
  std::string string(const nlohmann::json& j, const std::string& where) const;
  std::int64_t integer(const nlohmann::json& j, const std::string& where, std::int64_t lo, std::int64_t hi) const;
  double number(const nlohmann::json& j, const std::string& where) const;  // any finite number

 protected:
  std::string m_what;
  ExitCode m_code;
};

}  // namespace fish::io::detail
