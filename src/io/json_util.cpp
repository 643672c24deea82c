#include "json_util.h"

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
  bool parse_error(std::size_t, const std::string&, const json::exception& ex) override {
    m_error.message = stripJsonId(ex.what());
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

}  // namespace fish::io::detail
