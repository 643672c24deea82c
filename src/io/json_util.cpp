#include "json_util.h"

#include <cmath>

#include <utility>
#include <vector>

namespace fish::io::detail {

using json = nlohmann::json;

std::string quote(std::string_view s) {
  constexpr std::size_t k_max = 40;
  std::string cut(s.substr(0, k_max));
  std::string q = json(cut).dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > k_max) q.insert(q.size() - 1, "...");
  return q;
}

std::string sanitizeLine(std::string s) {
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  return s;
}

std::string stripJsonId(const char* what) {
  std::string s = what;
  if (!s.empty() && s[0] == '[') {
    std::size_t close = s.find("] ");
    if (close != std::string::npos) s.erase(0, close + 2);
  }
  return sanitizeLine(s);
}

namespace {

// SAX handler building the DOM while keeping a stack of (array index | object key) frames, so a parse error can
// name the value it happened in: "parts.body.strokes[0].radius".
class TrackingParser final : public nlohmann::json_sax<json> {
 public:
  TrackingParser(json& root, JsonLimits limits) : m_root(root), m_limits(limits) {}

  bool null() override { return value(nullptr); }
  bool boolean(bool v) override { return value(v); }
  bool number_integer(number_integer_t v) override { return value(v); }
  bool number_unsigned(number_unsigned_t v) override { return value(v); }
  bool number_float(number_float_t v, const string_t&) override { return value(v); }
  bool string(string_t& v) override { return value(std::move(v)); }
  bool binary(binary_t& v) override { return value(json::binary(std::move(v))); }
  bool start_object(std::size_t) override { return open(json::value_t::object, false); }
  bool key(string_t& k) override {
    m_frames.back().key = k;
    m_member = &(*m_stack.back())[k];
    return true;
  }
  bool end_object() override { return close(); }
  bool start_array(std::size_t) override { return open(json::value_t::array, true); }
  bool end_array() override { return close(); }
  bool parse_error(std::size_t position, const std::string&, const json::exception& ex) override {
    m_error.message = stripJsonId(ex.what());
    m_error.byte = position;
    m_error.where = path();
    return false;
  }

  const JsonParseError& error() const { return m_error; }

 private:
  struct Frame {
    bool array = false;
    std::size_t count = 0;  // elements added so far (arrays)
    std::string key;        // last key read (objects)
  };

  json& m_root;
  JsonLimits m_limits;
  std::vector<json*> m_stack;
  std::vector<Frame> m_frames;
  json* m_member = nullptr;
  std::size_t m_values = 0;
  JsonParseError m_error;

  // Refuses a value past the limits; the handler's `false` stops nlohmann's parser without calling parse_error.
  bool limitExceeded(const std::string& message) {
    m_error.message = message;
    m_error.where = path();
    return false;
  }

  template <class V>
  json* add(V&& v) {
    if (m_stack.empty()) {
      m_root = json(std::forward<V>(v));
      return &m_root;
    }
    json* top = m_stack.back();
    if (top->is_array()) {
      top->emplace_back(std::forward<V>(v));
      ++m_frames.back().count;
      return &top->back();
    }
    *m_member = json(std::forward<V>(v));
    return m_member;
  }
  bool countValue() {
    if (++m_values > m_limits.maxValues)
      return limitExceeded("more than " + std::to_string(m_limits.maxValues) + " JSON values");
    return true;
  }
  template <class V>
  bool value(V&& v) {
    if (!countValue()) return false;
    add(std::forward<V>(v));
    return true;
  }
  bool open(json::value_t t, bool array) {
    if (!countValue()) return false;
    if (m_frames.size() >= m_limits.maxDepth)
      return limitExceeded("nested deeper than " + std::to_string(m_limits.maxDepth) + " levels");
    m_stack.push_back(add(t));
    m_frames.push_back({array, 0, {}});
    return true;
  }
  bool close() {
    m_stack.pop_back();
    m_frames.pop_back();
    return true;
  }

  // Path of the value being parsed. In an enclosing array the current element is the last one added; in the
  // innermost array it is the one not yet added.
  std::string path() const {
    std::string p;
    for (std::size_t i = 0; i < m_frames.size(); ++i) {
      const Frame& f = m_frames[i];
      if (f.array) {
        std::size_t index = i + 1 < m_frames.size() ? f.count - 1 : f.count;
        // Appended piece by piece: GCC 12's -Wrestrict misfires on "[" + std::string (GCC bug 105329).
        p += '[';
        p += std::to_string(index);
        p += ']';
      } else if (!f.key.empty()) {
        if (!p.empty()) p += '.';
        p += sanitizeLine(f.key.substr(0, 40));
        if (f.key.size() > 40) p += "...";
      }
      if (p.size() > 200) return p.substr(0, 200) + "...";
    }
    return p;
  }
};

}  // namespace

bool parseJsonTracked(std::string_view text, json& out, JsonParseError& error, JsonLimits limits) {
  out = json();
  TrackingParser parser(out, limits);
  if (json::sax_parse(text, &parser, json::input_format_t::json, /*strict=*/true, /*ignore_comments=*/false))
    return true;
  error = parser.error();
  return false;
}

std::string numberText(double v) {
  if (std::isnan(v)) return "NaN";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return nlohmann::json(v).dump();
}

std::string describe(const nlohmann::json& j) {
  if (j.is_string()) return "the string " + quote(j.get_ref<const std::string&>());
  if (j.is_number_float()) return numberText(j.get<double>());
  if (j.is_number() || j.is_boolean() || j.is_null()) return j.dump();
  return std::string("an ") + j.type_name();  // "an object", "an array"
}

void JsonFields::fail(const std::string& where, const std::string& msg) const {
  throw Error(m_code, m_what + ": " + (where.empty() ? msg : where + " " + msg));
}

const nlohmann::json& JsonFields::need(const nlohmann::json& obj, const char* key, const std::string& where) const {
  auto it = obj.find(key);
  if (it == obj.end()) fail(where.empty() ? std::string(key) : where + "." + key, "is missing");
  return *it;
}

void JsonFields::onlyKeys(const nlohmann::json& obj, std::initializer_list<std::string_view> keys,
                          const std::string& where) const {
  for (const auto& item : obj.items()) {
    bool known = false;
    for (std::string_view k : keys) known = known || item.key() == k;
    if (!known) fail(where, "has unknown field " + quote(item.key()));
  }
}

const nlohmann::json& JsonFields::object(const nlohmann::json& j, const std::string& where) const {
  if (!j.is_object()) fail(where, "must be an object, got " + describe(j));
  return j;
}

const nlohmann::json& JsonFields::array(const nlohmann::json& j, const std::string& where) const {
  if (!j.is_array()) fail(where, "must be an array, got " + describe(j));
  return j;
}

bool JsonFields::boolean(const nlohmann::json& j, const std::string& where) const {
  if (!j.is_boolean()) fail(where, "must be true or false, got " + describe(j));
  return j.get<bool>();
}

std::string JsonFields::string(const nlohmann::json& j, const std::string& where) const {
  if (!j.is_string()) fail(where, "must be a string, got " + describe(j));
  return j.get<std::string>();
}

std::int64_t JsonFields::integer(const nlohmann::json& j, const std::string& where, std::int64_t lo,
                                 std::int64_t hi) const {
  const std::string range = "an integer in " + std::to_string(lo) + ".." + std::to_string(hi);
  if (!j.is_number_integer()) fail(where, "must be " + range + ", got " + describe(j));
  if (j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail(where, "must be " + range + ", got " + j.dump());
  const std::int64_t v = j.get<std::int64_t>();
  if (v < lo || v > hi) fail(where, "must be " + range + ", got " + j.dump());
  return v;
}

double JsonFields::number(const nlohmann::json& j, const std::string& where) const {
  if (!j.is_number()) fail(where, "must be a number, got " + describe(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(where, "must be a finite number, got " + numberText(v));
  return v;
}

}  // namespace fish::io::detail
