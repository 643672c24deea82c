#include "project_file.h"

#include <cfloat>
#include <cmath>
#include <initializer_list>
#include <new>
#include <span>
#include <string_view>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/base64.h"
#include "io/file_util.h"
#include "io/json_util.h"
#include "io/sha256.h"
#include "seg/image_io.h"

namespace fish::io {

namespace {

using json = nlohmann::json;
using Bytes = std::vector<std::uint8_t>;
using detail::quote;
using detail::sanitizeLine;
using detail::describe;
using detail::JsonFields;
using detail::stripJsonId;

constexpr std::string_view k_format = "fishmodel-project";
constexpr int k_minIterations = 1;
constexpr int k_maxIterations = 100;

std::string_view strokeKindName(StrokeKind k) {
  switch (k) {
    case StrokeKind::Foreground:
      return "foreground";
    case StrokeKind::Background:
      return "background";
    case StrokeKind::Erase:
      return "erase";
  }
  return {};
}

std::optional<StrokeKind> parseStrokeKind(std::string_view s) {
  for (StrokeKind k : {StrokeKind::Foreground, StrokeKind::Background, StrokeKind::Erase})
    if (strokeKindName(k) == s) return k;
  return std::nullopt;
}

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

bool finiteFloat(double v) { return std::isfinite(v) && std::fabs(v) <= FLT_MAX; }

// ----------------------------------------------------------------------------------------------------------------
// Saving. A project that could not be loaded back is refused here (a bug in the caller: ExitCode::Software), so
// every file we write passes parseProject.

[[noreturn]] void cannotSave(const std::string& msg) {
  throw Error(ExitCode::Software, "cannot save project: " + msg);
}

void checkSavable(const Project& project) {
  const Image& photo = project.photo;
  if (photo.empty()) cannotSave("it has no photo");
  if (photo.channels != 3)
    cannotSave("the photo has " + std::to_string(photo.channels) + " channels, expected 3 (RGB)");
  if (static_cast<std::uint64_t>(photo.width) * static_cast<std::uint64_t>(photo.height) > seg::kMaxPhotoPixels)
    cannotSave("the photo is larger than " + std::to_string(seg::kMaxPhotoPixels) + " pixels");
  if (photo.width > seg::kMaxImageSide || photo.height > seg::kMaxImageSide)
    cannotSave("the photo is wider or taller than " + std::to_string(seg::kMaxImageSide) + " pixels");
  if (photo.pixels.size() != static_cast<std::size_t>(photo.width) * photo.height * 3)
    cannotSave("the photo's pixel buffer does not match its size");
  const int iters = project.segmentation.iterations;
  if (iters < k_minIterations || iters > k_maxIterations)
    cannotSave("segmentation iterations " + std::to_string(iters) + " outside 1..100");
  for (Part p : kAllParts) {
    const PartState& s = project.part(p);
    const std::string name(partName(p));
    auto sameSize = [&](int w, int h, const char* what) {
      if (w != photo.width || h != photo.height)
        cannotSave("part " + name + " " + what + " is " + sizeText(w, h) + ", the photo is " +
                   sizeText(photo.width, photo.height));
    };
    if (!s.baseLabels.empty()) sameSize(s.baseLabels.width, s.baseLabels.height, "base labels");
    if (!s.mask.empty()) sameSize(s.mask.width, s.mask.height, "mask");
    if (!s.texture.empty()) {
      sameSize(s.texture.width, s.texture.height, "texture");
      if (s.texture.channels != 4) cannotSave("part " + name + " texture is not RGBA");
    }
    for (const Stroke& st : s.strokes) {
      if (strokeKindName(st.kind).empty()) cannotSave("part " + name + " has a stroke of unknown kind");
      if (!(std::isfinite(st.radius) && st.radius > 0)) cannotSave("part " + name + " has a stroke radius <= 0 or NaN");
      for (const glm::vec2& q : st.points)
        if (!std::isfinite(q.x) || !std::isfinite(q.y)) cannotSave("part " + name + " has a non-finite stroke point");
    }
    for (const glm::ivec2& q : s.contour)
      if (q.x < 0 || q.y < 0 || q.x >= photo.width || q.y >= photo.height)
        cannotSave("part " + name + " has a contour point outside the photo");
  }
}

json pngJson(const Bytes& png) { return base64Encode(png); }

// Decoded bytes per photo pixel of a part's images (base labels 1, mask 1, texture 4).
constexpr std::uint64_t k_labelBytes = 1, k_maskBytes = 1, k_textureBytes = 4, k_photoBytes = 3;

std::uint64_t partBytesPerPixel(const PartState& s) {
  return (s.baseLabels.empty() ? 0 : k_labelBytes) + (s.mask.empty() ? 0 : k_maskBytes) +
         (s.texture.empty() ? 0 : k_textureBytes);
}

}  // namespace

void checkProjectImageBudget(int width, int height, std::uint64_t partImageBytesPerPixel, const std::string& what) {
  const std::uint64_t px = static_cast<std::uint64_t>(std::max(width, 0)) * static_cast<std::uint64_t>(std::max(height, 0));
  const std::uint64_t bytes = px * (k_photoBytes + partImageBytesPerPixel);
  if (bytes > kMaxProjectImageBytes)
    throw Error(ExitCode::DataErr,
                what + ": its images take " + std::to_string((bytes + (1 << 20) - 1) >> 20) +
                    " MiB decoded (a " + sizeText(width, height) + " photo and part images of " +
                    std::to_string(partImageBytesPerPixel) + " bytes per pixel), more than the limit of " +
                    std::to_string(kMaxProjectImageBytes >> 20) + " MiB per project");
}

std::string serializeProject(const Project& project) {
  std::uint64_t perPixel = 0;
  for (const PartState& s : project.parts) perPixel += partBytesPerPixel(s);
  checkProjectImageBudget(project.photo.width, project.photo.height, perPixel, "cannot save project");
  checkSavable(project);
  const Image& photo = project.photo;
  Bytes photoPng = seg::encodePng(photo);

  json root = json::object();
  root["format"] = k_format;
  root["version"] = kProjectVersion;
  root["photo_path"] = project.photoPath;
  root["photo"] = {{"width", photo.width},
                   {"height", photo.height},
                   {"sha256", sha256Hex(photoPng)},
                   {"png", pngJson(photoPng)}};
  root["segmentation"] = {{"iterations", project.segmentation.iterations}};

  json parts = json::object();
  for (Part p : kAllParts) {
    const PartState& s = project.part(p);
    json pj = json::object();
    pj["base_labels"] = s.baseLabels.empty() ? json(nullptr) : pngJson(seg::encodeScribble(s.baseLabels));
    json strokes = json::array();
    for (const Stroke& st : s.strokes) {
      json pts = json::array();
      for (const glm::vec2& q : st.points) pts.push_back({q.x, q.y});
      strokes.push_back({{"kind", strokeKindName(st.kind)}, {"radius", st.radius}, {"points", std::move(pts)}});
    }
    pj["strokes"] = std::move(strokes);
    pj["mask"] = s.mask.empty() ? json(nullptr) : pngJson(seg::encodePng(s.mask));
    json contour = json::array();
    for (const glm::ivec2& q : s.contour) contour.push_back({q.x, q.y});
    pj["contour"] = std::move(contour);
    pj["texture"] = s.texture.empty() ? json(nullptr) : pngJson(seg::encodePng(s.texture));
    parts[std::string(partName(p))] = std::move(pj);
  }
  root["parts"] = std::move(parts);
  // photoPath is informational and may hold bytes that are not UTF-8 (Linux file names): those become U+FFFD
  // rather than failing the save.
  return root.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
}

namespace {

// ----------------------------------------------------------------------------------------------------------------
// Loading. Every access is type-checked; `where` is the JSON path of the value ("parts.body.strokes[2].radius")
// so each message says exactly which value is wrong.

class ProjectReader : private JsonFields {
 public:
  explicit ProjectReader(std::string what) : JsonFields(std::move(what), ExitCode::DataErr) {}

  Project read(const json& root) {
    if (!root.is_object()) fail("", "is not a project file (the top level is not a JSON object)");
    // Format first, so that some other JSON file is reported as such rather than as a missing field.
    const json& format = need(root, "format", "");
    if (!format.is_string() || format.get_ref<const std::string&>() != k_format)
      fail("", "is not a fishmodel project (format is " + describe(format) + ", expected \"" + std::string(k_format) +
                   "\")");
    const json& version = need(root, "version", "");
    if (!version.is_number_integer()) fail("version", "must be an integer, got " + describe(version));
    if (version != kProjectVersion)
      fail("", "has unsupported version " + version.dump() + " (this build reads version " +
                   std::to_string(kProjectVersion) + ")");
    onlyKeys(root, {"format", "version", "photo_path", "photo", "segmentation", "parts"}, "");

    Project project;
    project.photoPath = string(need(root, "photo_path", ""), "photo_path");
    const json& ph = object(need(root, "photo", ""), "photo");
    photoSize(ph);
    checkBudget(root);  // on the declared sizes, before any image is decoded
    project.photo = photo(ph);

    const json& seg = object(need(root, "segmentation", ""), "segmentation");
    onlyKeys(seg, {"iterations"}, "segmentation");
    project.segmentation.iterations = static_cast<int>(
        integer(need(seg, "iterations", "segmentation"), "segmentation.iterations", k_minIterations, k_maxIterations));

    const json& parts = object(need(root, "parts", ""), "parts");
    for (const auto& [key, value] : parts.items()) {
      std::optional<Part> p = parsePart(key);
      if (!p) {
        std::string names;
        for (Part q : kAllParts) names += (names.empty() ? "" : ", ") + std::string(partName(q));
        fail("parts", "has unknown part " + quote(key) + " (parts are " + names + ")");
      }
      project.part(*p) = part(value, "parts." + key);
    }
    return project;
  }

 private:
  int m_width = 0;
  int m_height = 0;

  // A coordinate or radius stored as float: finite and representable (1e39 would become inf as a float).
  float floatValue(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "must be a number, got " + describe(j));
    double v = j.get<double>();
    if (!finiteFloat(v)) fail(where, "must be a finite number, got " + j.dump());
    return static_cast<float>(v);
  }

  // png|null: nullopt for null, the decoded bytes for a base64 string.
  std::optional<Bytes> png(const json& j, const std::string& where) const {
    if (j.is_null()) return std::nullopt;
    if (!j.is_string()) fail(where, "must be a base64 PNG string or null, got " + describe(j));
    std::optional<Bytes> bytes = base64Decode(j.get_ref<const std::string&>());
    if (!bytes) fail(where, "is not valid base64");
    if (bytes->empty()) fail(where, "is an empty image");
    return bytes;
  }

  // Header check before decoding: the embedded PNG must be a PNG of the expected size, so a huge or mislabelled
  // image is refused before any pixel buffer is allocated.
  void checkHeader(const Bytes& bytes, const std::string& where, int w, int h) const {
    seg::ImageHeader header = decoding(where, [&] { return seg::readImageHeader(bytes, m_what + ": " + where); });
    if (header.format != "png") fail(where, "is not a PNG (found " + quote(header.format) + ")");
    if (header.width != w || header.height != h)
      fail(where, "is " + sizeText(header.width, header.height) + ", expected " + sizeText(w, h) +
                      (where == "photo.png" ? "" : " (the photo's size)"));
  }

  // Runs a decoder from fish_seg and makes whatever it throws a DataErr naming this file.
  template <class F>
  auto decoding(const std::string& where, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const Error& e) {
      if (e.code() == ExitCode::DataErr) throw;
      throw Error(ExitCode::DataErr, sanitizeLine(e.what()));
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      fail(where, std::string("cannot be decoded: ") + sanitizeLine(e.what()));
    }
  }

  // photo.width and photo.height into m_width, m_height: within the image limits of seg/image_io.h.
  void photoSize(const json& ph) {
    onlyKeys(ph, {"width", "height", "sha256", "png"}, "photo");
    const std::int64_t maxSide = seg::kMaxImageSide;
    m_width = static_cast<int>(integer(need(ph, "width", "photo"), "photo.width", 1, maxSide));
    m_height = static_cast<int>(integer(need(ph, "height", "photo"), "photo.height", 1, maxSide));
    if (static_cast<std::uint64_t>(m_width) * static_cast<std::uint64_t>(m_height) > seg::kMaxPhotoPixels)
      fail("photo", "is " + sizeText(m_width, m_height) + ", more than " + std::to_string(seg::kMaxPhotoPixels) +
                        " pixels");
  }

  // The memory budget over every image the file holds (all at the photo's size, which each header is checked
  // against before it is decoded). Fields of the wrong type count as nothing here: they are refused later.
  void checkBudget(const json& root) const {
    std::uint64_t perPixel = 0;
    const auto parts = root.find("parts");
    if (parts != root.end() && parts->is_object())
      for (const json& part : *parts) {
        if (!part.is_object()) continue;
        auto has = [&part](const char* field) {
          const auto it = part.find(field);
          return it != part.end() && it->is_string();
        };
        perPixel += (has("base_labels") ? k_labelBytes : 0) + (has("mask") ? k_maskBytes : 0) +
                    (has("texture") ? k_textureBytes : 0);
      }
    checkProjectImageBudget(m_width, m_height, perPixel, m_what);
  }

  Image photo(const json& ph) const {
    const int w = m_width, h = m_height;
    std::string sha = string(need(ph, "sha256", "photo"), "photo.sha256");
    bool hex = sha.size() == 64;
    for (char& c : sha) {
      if (c >= 'A' && c <= 'F') c = static_cast<char>(c - 'A' + 'a');
      hex = hex && ((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'));
    }
    if (!hex) fail("photo.sha256", "must be 64 hexadecimal digits");
    const json& pngJson = need(ph, "png", "photo");
    if (pngJson.is_null()) fail("photo.png", "is missing (null)");
    Bytes bytes = *png(pngJson, "photo.png");
    if (sha256Hex(bytes) != sha) fail("", "photo data corrupted (SHA-256 does not match photo.sha256)");
    checkHeader(bytes, "photo.png", w, h);
    Image img = decoding("photo.png", [&] { return seg::decodePng(bytes, m_what + ": photo.png"); });
    if (img.width != w || img.height != h) fail("photo.png", "decodes to " + sizeText(img.width, img.height));
    if (img.channels != 3) fail("photo.png", "must be an RGB image, got " + std::to_string(img.channels) + " channels");
    return img;
  }

  glm::vec2 point(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 2) fail(where, "must be a point [x, y], got " + describe(j));
    return {floatValue(j[0], where + "[0]"), floatValue(j[1], where + "[1]")};
  }

  glm::ivec2 pixel(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 2) fail(where, "must be a pixel [x, y], got " + describe(j));
    if (!j[0].is_number_integer() || !j[1].is_number_integer())
      fail(where, "must hold integer pixel coordinates, got " + describe(j[0]) + ", " + describe(j[1]));
    bool inside = true;
    std::int64_t v[2] = {0, 0};
    for (int i = 0; i < 2; ++i) {
      if (j[i].is_number_unsigned() && j[i].get<std::uint64_t>() > static_cast<std::uint64_t>(INT32_MAX))
        inside = false;
      else
        v[i] = j[i].get<std::int64_t>();
    }
    inside = inside && v[0] >= 0 && v[1] >= 0 && v[0] < m_width && v[1] < m_height;
    if (!inside) fail(where, j.dump() + " is outside the " + sizeText(m_width, m_height) + " photo");
    return {static_cast<int>(v[0]), static_cast<int>(v[1])};
  }

  Stroke stroke(const json& j, const std::string& where) const {
    object(j, where);
    onlyKeys(j, {"kind", "radius", "points"}, where);
    Stroke s;
    std::string kind = string(need(j, "kind", where), where + ".kind");
    std::optional<StrokeKind> k = parseStrokeKind(kind);
    if (!k) fail(where + ".kind", "must be \"foreground\", \"background\" or \"erase\", got " + quote(kind));
    s.kind = *k;
    const json& radius = need(j, "radius", where);
    if (!radius.is_number()) fail(where + ".radius", "must be a finite number > 0, got " + describe(radius));
    double r = radius.get<double>();
    if (!(finiteFloat(r) && static_cast<float>(r) > 0))
      fail(where + ".radius", "must be a finite number > 0, got " + radius.dump());
    s.radius = static_cast<float>(r);
    const json& pts = array(need(j, "points", where), where + ".points");
    s.points.reserve(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i)
      s.points.push_back(point(pts[i], where + ".points[" + std::to_string(i) + "]"));
    return s;
  }

  PartState part(const json& j, const std::string& where) const {
    object(j, where);
    onlyKeys(j, {"base_labels", "strokes", "mask", "contour", "texture"}, where);
    // Every field is optional (missing = none), so a hand-written project can list only what it has.
    auto field = [&](const char* key) -> const json* {
      auto it = j.find(key);
      return it == j.end() ? nullptr : &*it;
    };
    PartState s;
    if (const json* f = field("base_labels")) {
      const std::string w = where + ".base_labels";
      if (std::optional<Bytes> b = png(*f, w)) {
        checkHeader(*b, w, m_width, m_height);
        s.baseLabels = decoding(w, [&] { return seg::decodeScribble(*b, m_what + ": " + w, m_width, m_height); });
        if (s.baseLabels.width != m_width || s.baseLabels.height != m_height)
          fail(w, "decodes to " + sizeText(s.baseLabels.width, s.baseLabels.height));
      }
    }
    if (const json* f = field("strokes")) {
      const std::string w = where + ".strokes";
      array(*f, w);
      s.strokes.reserve(f->size());
      for (std::size_t i = 0; i < f->size(); ++i)
        s.strokes.push_back(stroke((*f)[i], w + "[" + std::to_string(i) + "]"));
    }
    if (const json* f = field("mask")) {
      const std::string w = where + ".mask";
      if (std::optional<Bytes> b = png(*f, w)) {
        checkHeader(*b, w, m_width, m_height);
        s.mask = decoding(w, [&] { return seg::decodeMask(*b, m_what + ": " + w); });
        if (s.mask.width != m_width || s.mask.height != m_height)
          fail(w, "decodes to " + sizeText(s.mask.width, s.mask.height));
      }
    }
    if (const json* f = field("contour")) {
      const std::string w = where + ".contour";
      array(*f, w);
      s.contour.reserve(f->size());
      for (std::size_t i = 0; i < f->size(); ++i)
        s.contour.push_back(pixel((*f)[i], w + "[" + std::to_string(i) + "]"));
    }
    if (const json* f = field("texture")) {
      const std::string w = where + ".texture";
      if (std::optional<Bytes> b = png(*f, w)) {
        checkHeader(*b, w, m_width, m_height);
        s.texture = decoding(w, [&] { return seg::decodePng(*b, m_what + ": " + w); });
        if (s.texture.width != m_width || s.texture.height != m_height)
          fail(w, "decodes to " + sizeText(s.texture.width, s.texture.height));
        if (s.texture.channels != 4)
          fail(w, "must be an RGBA image, got " + std::to_string(s.texture.channels) + " channels");
      }
    }
    return s;
  }
};

}  // namespace

namespace {

[[noreturn]] void notJson(const std::string& what, const detail::JsonParseError& error) {
  throw Error(ExitCode::DataErr, sanitizeLine(what) + ": not valid JSON" +
                                     (error.where.empty() ? "" : " at " + error.where) + ": " + error.message);
}

json parseRoot(const std::string& text, const std::string& what) {
  json root;
  detail::JsonParseError error;
  if (!detail::parseJsonTracked(text, root, error)) notJson(what, error);
  return root;
}

Project readRoot(const json& root, const std::string& what) {
  try {
    return ProjectReader(what).read(root);
  } catch (const Error&) {
    throw;
  } catch (const json::exception& e) {
    // Not expected (every access is checked first), but a library exception must never escape as such.
    throw Error(ExitCode::DataErr, sanitizeLine(what) + ": unexpected content: " + stripJsonId(e.what()));
  }
}

// The first bytes of a longer file: a syntax error inside them is the error the whole file has (the parser reads
// the same bytes up to there), and a top level that is not an object is no project however it goes on.
void checkPrefix(std::string_view prefix, std::uint64_t fileSize, const std::string& what) {
  if (prefix.size() >= fileSize) return;  // the whole file: parsed as usual
  json ignored;
  detail::JsonParseError error;
  if (!detail::parseJsonTracked(prefix, ignored, error) && error.byte < prefix.size()) notJson(what, error);
  std::size_t i = prefix.starts_with("\xEF\xBB\xBF") ? 3 : 0;  // nlohmann skips a UTF-8 byte order mark
  while (i < prefix.size() && (prefix[i] == ' ' || prefix[i] == '\t' || prefix[i] == '\n' || prefix[i] == '\r')) ++i;
  if (i < prefix.size() && prefix[i] != '{')
    throw Error(ExitCode::DataErr, sanitizeLine(what) + ": is not a project file (the top level is not a JSON object)");
}

}  // namespace

Project parseProject(const std::string& text, const std::string& what) { return readRoot(parseRoot(text, what), what); }

void saveProject(const Project& project, const std::filesystem::path& path) {
  writeFileAtomic(path, serializeProject(project));
}

Project loadProject(const std::filesystem::path& path) {
  const std::string what = displayPath(path);
  json root;
  {
    const std::string text = readFileLimited(path, kMaxProjectFileBytes, [&](std::string_view prefix, std::uint64_t size) {
      checkPrefix(prefix, size, what);
    });
    root = parseRoot(text, what);
  }  // the text is freed before the images are decoded
  return readRoot(root, what);
}

}  // namespace fish::io
