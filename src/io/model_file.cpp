#include "model_file.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <initializer_list>
#include <limits>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>
#include <utility>

#include <unordered_map>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <tiny_gltf.h>

#include "geom/error.h"
#include "geom/texture_fill.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/gltf_builder.h"
#include "io/json_util.h"
#include "seg/image_io.h"

namespace fish::io {

namespace {

using json = nlohmann::json;
using Bytes = std::vector<std::uint8_t>;
using detail::quote;
using detail::describe;
using detail::numberText;
using detail::sanitizeLine;

// ---------------------------------------------------------------------------------------------------------------
// Limits of what a model file may ask the loader for. Ours stay far below each (a 400-section model has a ~1 MB
// JSON chunk with ~60k values and about 50 glTF objects); each limit caps memory that a small file could otherwise
// make the JSON parsers or tinygltf allocate, or recursion depth in tinygltf's recursive copies of "extras".
constexpr std::size_t k_maxJsonChunkBytes = std::size_t{64} << 20;
constexpr detail::JsonLimits k_jsonLimits{/*maxDepth=*/64, /*maxValues=*/1'000'000};
constexpr std::size_t k_maxGltfObjects = 4096;  // entries of each top-level glTF array (nodes, accessors, ...)
constexpr std::size_t k_maxSplinePoints = 4096; // control points of an outline spline
constexpr double k_maxCoordinate = 1e9;         // |coordinate| in photo pixels, so float meshes stay finite

constexpr std::uint32_t k_chunkJson = 0x4E4F534A;  // "JSON" read as a little-endian uint32
constexpr std::uint32_t k_chunkBin = 0x004E4942;   // "BIN\0"
constexpr const char* k_root = "asset.extras.fishmodel";

// A member added to one of these structs must be saved and loaded here (and compared in the tests): these
// structured bindings stop compiling ("N names provided ... decomposes into M elements") until this file is updated.
[[maybe_unused]] void memberGuards(const FishModel& m, const ModelParams& p, const BodyAxis& a, const BodySection& s,
                                   const FinModel& f, const FinSettings& fs, const ClosedBSpline& c,
                                   const MeshData& md, const FinMesh& fm) {
  [[maybe_unused]] const auto& [m1, m2, m3, m4, m5, m6, m7, m8, m9, m10, m11] = m;
  [[maybe_unused]] const auto& [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10, p11, p12, p13] = p;
  [[maybe_unused]] const auto& [a1, a2, a3, a4] = a;
  [[maybe_unused]] const auto& [s1, s2, s3, s4, s5] = s;
  [[maybe_unused]] const auto& [f1, f2, f3, f4, f5, f6, f7, f8, f9, f10] = f;
  [[maybe_unused]] const auto& [fs1, fs2, fs3, fs4, fs5] = fs;
  [[maybe_unused]] const auto& [c1] = c;
  [[maybe_unused]] const auto& [md1, md2, md3, md4] = md;
  [[maybe_unused]] const auto& [fm1, fm2, fm3, fm4, fm5] = fm;
}

std::string str(std::size_t v) { return std::to_string(v); }
std::string sizeText(std::uint64_t w, std::uint64_t h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string hex32(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

bool textureBudgetFits(int width, int height, std::size_t textures) {
  return static_cast<std::uint64_t>(std::max(width, 0)) * static_cast<std::uint64_t>(std::max(height, 0)) * 4 *
             textures <=
         kMaxModelTextureBytes;
}
std::string textureBudgetMessage(int width, int height, std::size_t textures) {
  const std::uint64_t bytes = static_cast<std::uint64_t>(width) * static_cast<std::uint64_t>(height) * 4 * textures;
  return str(textures) + " textures of " + sizeText(width, height) + " take " + str((bytes + (1 << 20) - 1) >> 20) +
         " MiB decoded (photo-size RGBA each), more than the limit of " + str(kMaxModelTextureBytes >> 20) +
         " MiB per model";
}

bool isFin(Part p) { return p != Part::Body; }


// ---------------------------------------------------------------------------------------------------------------
// Reading asset.extras.fishmodel. Every access is type-checked and `where` is the JSON path of the value, so each
// message says exactly which value is wrong. Used by the loader and, on the writer's own JSON, before every save.

// Where textures come from: the loaded glTF's images (loader), or nowhere (the writer checking its own JSON; it
// checks textures itself).
struct ImageSource {
  const tinygltf::Model* gltf = nullptr;
  bool byName = false;  // another program's file: an image not named after its part is looked up by name
};

class ModelReader : private detail::JsonFields {
 public:
  // `what` starts every message: the file name when loading, "cannot save model" when checking before a save.
  ModelReader(std::string what, ExitCode code, ImageSource images)
      : JsonFields(std::move(what), code), m_images(images) {}

  // `root`: where `fm` is in the file (asset.extras.fishmodel, or a scene's copy), for the messages.
  FishModel read(const json& fm, const std::string& root = k_root) {
    const std::string r = root;
    object(fm, r);
    // Version first, so a newer file is reported as such rather than as a field we do not know.
    const json& version = need(fm, "version", r);
    if (!version.is_number_integer()) fail(r + ".version", "must be an integer, got " + describe(version));
    if (version != kModelVersion)
      fail("", "model file version " + version.dump() + " is not supported (this build reads version " +
                   std::to_string(kModelVersion) + ")");
    onlyKeys(fm, {"version", "photo", "params", "body", "fins", "eye"}, r);

    FishModel m;
    readPhoto(need(fm, "photo", r), r + ".photo", m);
    checkBudget(fm);  // on the declared sizes, before any texture is decoded
    m.params = readParams(need(fm, "params", r), r + ".params");
    readBody(need(fm, "body", r), r + ".body", m);
    const json& fins = need(fm, "fins", r);
    if (!fins.is_null()) {  // tinygltf 2.7.0 writes an empty array as null
      array(fins, r + ".fins");
      const std::size_t maxFins = kPartCount - 1;
      if (fins.size() > maxFins)
        fail(r + ".fins", "has " + str(fins.size()) + " fins, at most " + str(maxFins) + " (one per fin kind)");
      for (std::size_t i = 0; i < fins.size(); ++i) {
        m.fins.push_back(readFin(fins[i], r + ".fins[" + str(i) + "]"));
        for (std::size_t j = 0; j < i; ++j)
          if (m.fins[j].kind == m.fins[i].kind)
            fail(r + ".fins[" + str(i) + "].kind",
                 "repeats " + quote(partName(m.fins[i].kind)) + " (one fin per kind; fins[" + str(j) + "] has it)");
      }
    }
    if (auto eye = fm.find("eye"); eye != fm.end()) m.eye = readEye(*eye, r + ".eye");  // optional: absent = none
    return m;
  }

 private:
  ImageSource m_images;
  int m_width = 0, m_height = 0;

  // Any finite number (JSON cannot spell NaN or Inf, but a value can still be out of a double's range when it
  // comes from somewhere else than our parser, and the writer checks its own doubles here).
  double nonNegative(const json& j, const std::string& where) const {
    const double v = number(j, where);
    if (v < 0) fail(where, "must be >= 0, got " + numberText(v));
    return v;
  }

  double coordinate(const json& j, const std::string& where) const {
    const double v = number(j, where);
    if (std::fabs(v) > k_maxCoordinate) fail(where, "must be within +-1e9 pixels, got " + numberText(v));
    return v;
  }

  glm::dvec2 point(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 2) fail(where, "must be a point [x, y], got " + describe(j));
    return {coordinate(j[0], where + "[0]"), coordinate(j[1], where + "[1]")};
  }

  // A closed spline's control points: between minPoints and maxPoints of them.
  ClosedBSpline spline(const json& j, const std::string& where, std::size_t minPoints, std::size_t maxPoints) const {
    array(j, where);
    if (j.size() < minPoints || j.size() > maxPoints)
      fail(where, "has " + str(j.size()) + " control points, expected " +
                      (minPoints == maxPoints ? str(minPoints) : str(minPoints) + ".." + str(maxPoints)));
    ClosedBSpline s;
    s.control.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) s.control.push_back(point(j[i], where + "[" + str(i) + "]"));
    return s;
  }

  void fitError(const json& j, const std::string& where, double& mean, double& max) const {
    if (!j.is_array() || j.size() != 2) fail(where, "must be [mean, max], got " + describe(j));
    mean = nonNegative(j[0], where + "[0]");
    max = nonNegative(j[1], where + "[1]");
  }

  void readPhoto(const json& j, const std::string& w, FishModel& m) {
    object(j, w);
    onlyKeys(j, {"width", "height"}, w);
    const std::int64_t maxSide = seg::kMaxImageSide;  // textures are photo-size: GL draws them up to this
    m.photoWidth = m_width = integer(need(j, "width", w), w + ".width", 1, maxSide);
    m.photoHeight = m_height = integer(need(j, "height", w), w + ".height", 1, maxSide);
    if (static_cast<std::uint64_t>(m_width) * static_cast<std::uint64_t>(m_height) > seg::kMaxPhotoPixels)
      fail(w, "is " + sizeText(m_width, m_height) + ", more than " + str(seg::kMaxPhotoPixels) + " pixels");
  }

  EyeModel readEye(const json& j, const std::string& w) const {
    object(j, w);
    onlyKeys(j, {"center", "radius"}, w);
    EyeModel e;
    e.center = point(need(j, "center", w), w + ".center");
    e.radius = nonNegative(need(j, "radius", w), w + ".radius");
    if (!(e.radius > 0.0) || e.radius > std::max(m_width, m_height))
      fail(w + ".radius", "must be in (0, " + std::to_string(std::max(m_width, m_height)) + "], got " +
                              numberText(e.radius));
    return e;
  }

  ModelParams readParams(const json& j, const std::string& w) const {
    object(j, w);
    onlyKeys(j,
             {"sections", "section_points", "section_samples", "body_spline_points", "fin_spline_points",
              "fin_kind_spline_points", "depth_ratio", "depth_scale", "head_override", "tilt_override_degrees",
              "depth_profile", "eyes", "length_m"},
             w);
    ModelParams p;
    auto count = [&](const char* key) { return integer(need(j, key, w), w + "." + key, INT_MIN, INT_MAX); };
    p.sections = count("sections");
    p.sectionPoints = count("section_points");
    p.sectionSamples = count("section_samples");
    p.bodySplinePoints = count("body_spline_points");
    p.finSplinePoints = count("fin_spline_points");
    if (auto kinds = j.find("fin_kind_spline_points"); kinds != j.end()) {  // optional: written when any is set
      const std::string wk = w + ".fin_kind_spline_points";
      object(*kinds, wk);
      for (auto it = kinds->begin(); it != kinds->end(); ++it) {
        const std::optional<Part> kind = parsePart(it.key());
        if (!kind || *kind == Part::Body) fail(wk, "names no fin kind: " + describe(json(it.key())));
        p.finKindSplinePoints[static_cast<std::size_t>(partIndex(*kind))] =
            integer(it.value(), wk + "." + it.key(), INT_MIN, INT_MAX);
      }
    }
    p.depthRatio = number(need(j, "depth_ratio", w), w + ".depth_ratio");
    p.depthScale = number(need(j, "depth_scale", w), w + ".depth_scale");
    const json& head = need(j, "head_override", w);
    if (head == "right")
      p.headRight = true;
    else if (head == "left")
      p.headRight = false;
    else if (head != "auto")
      fail(w + ".head_override", "must be \"auto\", \"right\" or \"left\", got " + describe(head));
    const json& tilt = need(j, "tilt_override_degrees", w);
    if (tilt != "auto") {
      if (!tilt.is_number()) fail(w + ".tilt_override_degrees", "must be \"auto\" or a number, got " + describe(tilt));
      p.tiltDegrees = number(tilt, w + ".tilt_override_degrees");
    }
    // Optional (absent: the defaults, as in files from before they existed).
    if (auto dp = j.find("depth_profile"); dp != j.end()) {
      const std::optional<DepthProfile> profile =
          dp->is_string() ? parseDepthProfile(dp->get_ref<const std::string&>()) : std::nullopt;
      if (!profile) fail(w + ".depth_profile", "must be \"paper\" or \"natural\", got " + describe(*dp));
      p.depthProfile = *profile;
    }
    if (auto eyes = j.find("eyes"); eyes != j.end()) p.eyes = boolean(*eyes, w + ".eyes");
    if (auto len = j.find("length_m"); len != j.end()) p.lengthMetres = number(*len, w + ".length_m");
    // The ranges are the model builder's (one definition for the CLI, the editor and files).
    try {
      checkParams(p);
    } catch (const Error& e) {
      fail(w, "are out of range: " + sanitizeLine(e.what()));
    }
    return p;
  }

  void readBody(const json& j, const std::string& w, FishModel& m) const {
    object(j, w);
    onlyKeys(j, {"outline", "fit_error", "axis", "sections", "texture"}, w);
    m.bodyOutline = spline(need(j, "outline", w), w + ".outline", 3, k_maxSplinePoints);
    fitError(need(j, "fit_error", w), w + ".fit_error", m.fitMeanError, m.fitMaxError);

    const std::string wa = w + ".axis";
    const json& ax = object(need(j, "axis", w), wa);
    onlyKeys(ax, {"tail", "snout", "head_right", "tilt_degrees"}, wa);
    m.axis.tail = point(need(ax, "tail", wa), wa + ".tail");
    m.axis.snout = point(need(ax, "snout", wa), wa + ".snout");
    m.axis.headRight = boolean(need(ax, "head_right", wa), wa + ".head_right");
    m.axis.tiltDegrees = number(need(ax, "tilt_degrees", wa), wa + ".tilt_degrees");

    const std::string ws = w + ".sections";
    const json& secs = array(need(j, "sections", w), ws);
    if (secs.size() != static_cast<std::size_t>(m.params.sections))
      fail(ws, "has " + str(secs.size()) + " sections, but params.sections is " + std::to_string(m.params.sections));
    m.sections.reserve(secs.size());
    double previous = 0.0;
    for (std::size_t k = 0; k < secs.size(); ++k) {
      const std::string wk = ws + "[" + str(k) + "]";
      const json& sj = object(secs[k], wk);
      onlyKeys(sj, {"s", "center", "a", "b", "shape"}, wk);
      BodySection sec;
      sec.s = number(need(sj, "s", wk), wk + ".s");
      if (!(sec.s > previous && sec.s < 1.0))
        fail(wk + ".s", "must be in (0, 1) and larger than the previous section's, got " + numberText(sec.s));
      previous = sec.s;
      sec.center = point(need(sj, "center", wk), wk + ".center");
      sec.a = nonNegative(need(sj, "a", wk), wk + ".a");
      sec.b = nonNegative(need(sj, "b", wk), wk + ".b");
      const auto points = static_cast<std::size_t>(m.params.sectionPoints);
      sec.shape = spline(need(sj, "shape", wk), wk + ".shape", points, points);
      m.sections.push_back(std::move(sec));
    }
    m.bodyTexture = texture(need(j, "texture", w), w + ".texture", "body");
  }

  FinModel readFin(const json& j, const std::string& w) const {
    object(j, w);
    onlyKeys(j, {"kind", "outline", "fit_error", "base", "depth", "paired", "settings", "texture"}, w);
    FinModel f;
    const json& kind = need(j, "kind", w);
    std::optional<Part> part = kind.is_string() ? parsePart(kind.get_ref<const std::string&>()) : std::nullopt;
    if (!part || !isFin(*part)) {
      std::string names;
      for (Part q : kAllParts)
        if (isFin(q)) names += (names.empty() ? "" : ", ") + std::string(partName(q));
      fail(w + ".kind", "must be a fin kind (" + names + "), got " + describe(kind));
    }
    f.kind = *part;
    f.outline = spline(need(j, "outline", w), w + ".outline", 3, k_maxSplinePoints);
    fitError(need(j, "fit_error", w), w + ".fit_error", f.fitMeanError, f.fitMaxError);
    const json& base = need(j, "base", w);
    if (!base.is_array() || base.size() != 2)
      fail(w + ".base", "must be two points [[x, y], [x, y]], got " + describe(base));
    f.baseA = point(base[0], w + ".base[0]");
    f.baseB = point(base[1], w + ".base[1]");
    f.depth = coordinate(need(j, "depth", w), w + ".depth");
    f.paired = boolean(need(j, "paired", w), w + ".paired");
    const std::string ws = w + ".settings";
    const json& st = object(need(j, "settings", w), ws);
    onlyKeys(st, {"along", "up", "opening_degrees", "tilt_degrees", "thickness_percent"}, ws);
    f.settings.along = coordinate(need(st, "along", ws), ws + ".along");
    f.settings.up = coordinate(need(st, "up", ws), ws + ".up");
    f.settings.openingDegrees = number(need(st, "opening_degrees", ws), ws + ".opening_degrees");
    f.settings.tiltDegrees = number(need(st, "tilt_degrees", ws), ws + ".tilt_degrees");
    if (auto th = st.find("thickness_percent"); th != st.end()) {  // optional: absent = the default
      f.settings.thicknessPercent = number(*th, ws + ".thickness_percent");
      if (!(f.settings.thicknessPercent >= kMinFinThicknessPercent &&
            f.settings.thicknessPercent <= kMaxFinThicknessPercent))
        fail(ws + ".thickness_percent", "must be in " + numberText(kMinFinThicknessPercent) + ".." +
                                            numberText(kMaxFinThicknessPercent) + ", got " +
                                            numberText(f.settings.thicknessPercent));
    }
    f.texture = texture(need(j, "texture", w), w + ".texture", std::string(partName(f.kind)));
    return f;
  }

  // The memory budget: every texture that is not "none" becomes a photo-size RGBA image. Values of the wrong type
  // count as textures here (they are refused later).
  void checkBudget(const json& fm) const {
    std::size_t textures = 0;
    auto count = [&](const json& part) {
      if (!part.is_object()) return;
      const auto t = part.find("texture");
      if (t != part.end() && *t != "none") ++textures;
    };
    if (const auto body = fm.find("body"); body != fm.end()) count(*body);
    if (const auto fins = fm.find("fins"); fins != fm.end() && fins->is_array())
      for (const json& f : *fins) count(f);
    if (!textureBudgetFits(m_width, m_height, textures))
      fail("", textureBudgetMessage(m_width, m_height, textures));
  }

  // Runs a decoder from fish_seg and makes whatever it throws a DataErr naming this file.
  template <class F>
  auto decoding(const std::string& where, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const Error& e) {
      if (e.code() == ExitCode::DataErr) throw;
      fail(where, std::string("cannot be decoded: ") + sanitizeLine(e.what()));
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      fail(where, std::string("cannot be decoded: ") + sanitizeLine(e.what()));
    }
  }

  // "none", or a crop rectangle of the photo-size RGBA texture stored as a PNG image of the glTF file. The writer
  // names each image after its part (`name`); another exporter (Blender) may reorder the images but keeps their
  // names, so when images[index] is not named `name` and exactly one image is, that one is the texture.
  Image texture(const json& j, const std::string& w, const std::string& name) const {
    if (j == "none") return Image();
    if (!j.is_object()) fail(w, "must be \"none\" or an object {image, offset, size}, got " + describe(j));
    onlyKeys(j, {"image", "offset", "size"}, w);
    const int index = integer(need(j, "image", w), w + ".image", 0, INT_MAX);
    const json& off = need(j, "offset", w);
    const json& size = need(j, "size", w);
    if (!off.is_array() || off.size() != 2) fail(w + ".offset", "must be [x, y], got " + describe(off));
    if (!size.is_array() || size.size() != 2) fail(w + ".size", "must be [width, height], got " + describe(size));
    const int x = integer(off[0], w + ".offset[0]", 0, m_width - 1);
    const int y = integer(off[1], w + ".offset[1]", 0, m_height - 1);
    const int cw = integer(size[0], w + ".size[0]", 1, m_width - x);
    const int ch = integer(size[1], w + ".size[1]", 1, m_height - y);
    if (!m_images.gltf) return Image();

    const auto& images = m_images.gltf->images;
    std::size_t at = static_cast<std::size_t>(index);
    if (m_images.byName && (at >= images.size() || images[at].name != name)) {
      std::size_t named = images.size(), count = 0;
      for (std::size_t i = 0; i < images.size(); ++i)
        if (images[i].name == name) {
          named = i;
          ++count;
        }
      if (count == 1) at = named;
    }
    if (at >= images.size())
      fail(w + ".image", "refers to images[" + std::to_string(index) + "], the file has " + str(images.size()));
    const tinygltf::Image& img = images[at];
    const std::string wi = "images[" + std::to_string(at) + "]";
    if (img.mimeType != "image/png") fail(wi, "must be a PNG (mimeType \"image/png\"), got " + quote(img.mimeType));
    if (img.image.empty()) fail(wi, "has no data");
    const std::span<const std::uint8_t> bytes(img.image.data(), img.image.size());
    // Header first: the PNG must be the size the crop says before any pixel buffer is allocated.
    const std::string what = m_what + ": " + wi;
    const seg::ImageHeader header = decoding(wi, [&] { return seg::readImageHeader(bytes, what); });
    if (header.format != "png") fail(wi, "is not a PNG (found " + quote(header.format) + ")");
    if (header.width != cw || header.height != ch)
      fail(wi, "is " + sizeText(header.width, header.height) + ", but " + w + ".size is " + sizeText(cw, ch));
    const Image crop = decoding(wi, [&] { return seg::decodePng(bytes, what); });
    if (crop.width != cw || crop.height != ch) fail(wi, "decodes to " + sizeText(crop.width, crop.height));
    if (crop.channels != 4) fail(wi, "must be an RGBA image, got " + std::to_string(crop.channels) + " channels");

    Image full(m_width, m_height, 4);
    const std::size_t rowBytes = static_cast<std::size_t>(cw) * 4;
    for (int r = 0; r < ch; ++r) std::memcpy(full.at(x, y + r), crop.at(0, r), rowBytes);
    return full;
  }
};

// ---------------------------------------------------------------------------------------------------------------
// Writing.

[[noreturn]] void cannotSave(const std::string& msg) { throw Error(ExitCode::Software, "cannot save model: " + msg); }

// A texture crop rectangle, photo pixels, half-open [x0, x1) x [y0, y1).
struct Rect {
  int x0 = INT_MAX, y0 = INT_MAX, x1 = INT_MIN, y1 = INT_MIN;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  void add(int ax0, int ay0, int ax1, int ay1) {
    x0 = std::min(x0, ax0);
    y0 = std::min(y0, ay0);
    x1 = std::max(x1, ax1);
    y1 = std::max(y1, ay1);
  }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// Texture of one part as stored: the crop of the photo-size texture and where it sits.
struct StoredTexture {
  int image = -1;  // glTF image index; -1 = no texture
  Rect rect;
};

json pointJson(glm::dvec2 p) { return json::array({p.x, p.y}); }

json splineJson(const ClosedBSpline& s) {
  json a = json::array();
  for (const glm::dvec2& p : s.control) a.push_back(pointJson(p));
  return a;
}

json textureJson(const StoredTexture& t) {
  if (t.image < 0) return "none";
  return {{"image", t.image},
          {"offset", json::array({t.rect.x0, t.rect.y0})},
          {"size", json::array({t.rect.width(), t.rect.height()})}};
}

json extrasJson(const FishModel& m, const StoredTexture& bodyTex, const std::vector<StoredTexture>& finTex) {
  const ModelParams& p = m.params;
  json params = {{"sections", p.sections},
                 {"section_points", p.sectionPoints},
                 {"section_samples", p.sectionSamples},
                 {"body_spline_points", p.bodySplinePoints},
                 {"fin_spline_points", p.finSplinePoints},
                 {"depth_ratio", p.depthRatio},
                 {"depth_scale", p.depthScale},
                 {"head_override", !p.headRight ? "auto" : (*p.headRight ? "right" : "left")},
                 {"tilt_override_degrees", p.tiltDegrees ? json(*p.tiltDegrees) : json("auto")}};
  json kinds = json::object();
  for (Part k : kAllParts)
    if (const int n = p.finKindSplinePoints[static_cast<std::size_t>(partIndex(k))]; n != 0) kinds[partName(k)] = n;
  if (!kinds.empty()) params["fin_kind_spline_points"] = kinds;  // absent: all 0 (files from before keep their bytes)
  // Likewise written only when not the default.
  if (p.depthProfile != DepthProfile::Paper) params["depth_profile"] = std::string(depthProfileName(p.depthProfile));
  if (!p.eyes) params["eyes"] = false;
  if (p.lengthMetres != kDefaultLengthMetres) params["length_m"] = p.lengthMetres;
  json sections = json::array();
  for (const BodySection& s : m.sections)
    sections.push_back(
        {{"s", s.s}, {"center", pointJson(s.center)}, {"a", s.a}, {"b", s.b}, {"shape", splineJson(s.shape)}});
  json body = {{"outline", splineJson(m.bodyOutline)},
               {"fit_error", json::array({m.fitMeanError, m.fitMaxError})},
               {"axis",
                {{"tail", pointJson(m.axis.tail)},
                 {"snout", pointJson(m.axis.snout)},
                 {"head_right", m.axis.headRight},
                 {"tilt_degrees", m.axis.tiltDegrees}}},
               {"sections", std::move(sections)},
               {"texture", textureJson(bodyTex)}};
  json fins = json::array();
  for (std::size_t i = 0; i < m.fins.size(); ++i) {
    const FinModel& f = m.fins[i];
    fins.push_back({{"kind", std::string(partName(f.kind))},
                    {"outline", splineJson(f.outline)},
                    {"fit_error", json::array({f.fitMeanError, f.fitMaxError})},
                    {"base", json::array({pointJson(f.baseA), pointJson(f.baseB)})},
                    {"depth", f.depth},
                    {"paired", f.paired},
                    {"settings",
                     {{"along", f.settings.along},
                      {"up", f.settings.up},
                      {"opening_degrees", f.settings.openingDegrees},
                      {"tilt_degrees", f.settings.tiltDegrees}}},
                    {"texture", textureJson(finTex[i])}});
    if (f.settings.thicknessPercent != kDefaultFinThicknessPercent)
      fins.back()["settings"]["thickness_percent"] = f.settings.thicknessPercent;
  }
  json out = {{"version", kModelVersion},
              {"photo", {{"width", m.photoWidth}, {"height", m.photoHeight}}},
              {"params", std::move(params)},
              {"body", std::move(body)},
              {"fins", std::move(fins)}};
  if (m.eye) out["eye"] = {{"center", pointJson(m.eye->center)}, {"radius", m.eye->radius}};
  return out;
}

// nlohmann -> tinygltf::Value for asset.extras. (tinygltf drops nulls and writes empty arrays as null; the schema
// has no nulls, and the reader takes "fins": null as no fins.)
tinygltf::Value toValue(const json& j) {
  switch (j.type()) {
    case json::value_t::object: {
      tinygltf::Value::Object o;
      for (const auto& [k, v] : j.items()) o.emplace(k, toValue(v));
      return tinygltf::Value(std::move(o));
    }
    case json::value_t::array: {
      tinygltf::Value::Array a;
      a.reserve(j.size());
      for (const json& v : j) a.push_back(toValue(v));
      return tinygltf::Value(std::move(a));
    }
    case json::value_t::string:
      return tinygltf::Value(j.get<std::string>());
    case json::value_t::boolean:
      return tinygltf::Value(j.get<bool>());
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: {
      // tinygltf's integers are int; ours are counts, indices and pixel sizes, all far below INT_MAX.
      if (j.is_number_unsigned() ? j.get<std::uint64_t>() > INT_MAX
                                 : (j.get<std::int64_t>() < INT_MIN || j.get<std::int64_t>() > INT_MAX))
        cannotSave("an integer parameter does not fit 32 bits");
      return tinygltf::Value(static_cast<int>(j.get<std::int64_t>()));
    }
    case json::value_t::number_float:
      return tinygltf::Value(j.get<double>());
    default:
      cannotSave("internal error: a null value in the model extras");
  }
}

void checkTexture(const FishModel& m, const Image& t, const std::string& name) {
  if (t.empty()) {
    if (t.width != 0 || t.height != 0 || t.channels != 0 || !t.pixels.empty())
      cannotSave(name + " texture is half empty (" + sizeText(std::max(t.width, 0), std::max(t.height, 0)) + ")");
    return;
  }
  if (t.width != m.photoWidth || t.height != m.photoHeight)
    cannotSave(name + " texture is " + sizeText(t.width, t.height) + ", the photo is " +
               sizeText(m.photoWidth, m.photoHeight));
  if (t.channels != 4) cannotSave(name + " texture has " + std::to_string(t.channels) + " channels, expected 4 (RGBA)");
  if (t.pixels.size() != static_cast<std::size_t>(t.width) * t.height * 4)
    cannotSave(name + " texture's pixel buffer does not match its size");
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }
bool finite(const glm::vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }

void checkMesh(const MeshData& mesh, const std::string& name) {
  const std::size_t n = mesh.positions.size();
  if (mesh.normals.size() != n || mesh.uvs.size() != n)
    cannotSave(name + " mesh has " + str(n) + " positions, " + str(mesh.normals.size()) + " normals and " +
               str(mesh.uvs.size()) + " UVs");
  if (n > UINT32_MAX) cannotSave(name + " mesh has too many vertices");
  if (mesh.indices.size() % 3 != 0) cannotSave(name + " mesh index count is not a multiple of 3");
  if (n == 0 && !mesh.indices.empty()) cannotSave(name + " mesh has triangles but no vertices");
  for (std::uint32_t i : mesh.indices)
    if (i >= n) cannotSave(name + " mesh has an index past its vertices");
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite(mesh.positions[i]) || !finite(mesh.normals[i]) || !finite(mesh.uvs[i]))
      cannotSave(name + " mesh has a non-finite position, normal or UV at vertex " + str(i));
    if (glm::length(mesh.normals[i]) < 1e-6f) cannotSave(name + " mesh has a zero normal at vertex " + str(i));
  }
}

// Which fin each fin mesh belongs to (FinMesh::fin), checked: at most one mesh and one twin per fin.
std::vector<std::size_t> matchFinMeshes(const FishModel& m, const std::vector<FinMesh>& fins) {
  std::vector<std::size_t> owner;
  std::vector<int> seen(m.fins.size() * 2, 0);
  for (const FinMesh& fm : fins) {
    const std::string name = std::string(partName(fm.kind)) + (fm.twin ? " twin" : "");
    if (fm.fin < 0 || static_cast<std::size_t>(fm.fin) >= m.fins.size())
      cannotSave("a " + name + " fin mesh refers to fin " + std::to_string(fm.fin) + ", the model has " +
                 str(m.fins.size()));
    const auto i = static_cast<std::size_t>(fm.fin);
    if (m.fins[i].kind != fm.kind) cannotSave("a " + name + " fin mesh refers to a fin of another kind");
    if (fm.twin && !m.fins[i].paired) cannotSave("a " + name + " fin mesh belongs to a fin that is not paired");
    if (seen[2 * i + (fm.twin ? 1 : 0)]++) cannotSave("two " + name + " fin meshes for one fin");
    owner.push_back(i);
  }
  return owner;
}

// The bounding box of the non-zero pixels of `t` (any channel).
Rect nonZeroBounds(const Image& t) {
  Rect r;
  const std::size_t rowBytes = static_cast<std::size_t>(t.width) * 4;
  for (int y = 0; y < t.height; ++y) {
    const std::uint8_t* row = t.at(0, y);
    const std::uint8_t* first = std::find_if(row, row + rowBytes, [](std::uint8_t v) { return v != 0; });
    if (first == row + rowBytes) continue;
    const std::uint8_t* last = row + rowBytes - 1;
    while (*last == 0) --last;
    r.add(static_cast<int>((first - row) / 4), y, static_cast<int>((last - row) / 4) + 1, y + 1);
  }
  return r;
}

// Adds the texels around each UV (bilinear filtering reads the one on either side) to `r`; UVs are normalized,
// (0, 0) = top-left of the photo-size texture, (1, 1) = bottom-right.
void addUvBounds(Rect& r, const MeshData& mesh, int w, int h) {
  for (const glm::vec2& uv : mesh.uvs) {
    const double x = static_cast<double>(uv.x) * w, y = static_cast<double>(uv.y) * h;
    const double cx = std::clamp(x, 0.0, static_cast<double>(w)), cy = std::clamp(y, 0.0, static_cast<double>(h));
    r.add(static_cast<int>(std::floor(cx)) - 1, static_cast<int>(std::floor(cy)) - 1,
          static_cast<int>(std::ceil(cx)) + 1, static_cast<int>(std::ceil(cy)) + 1);
  }
}

Image cropImage(const Image& t, const Rect& r) {
  Image c(r.width(), r.height(), 4);
  const std::size_t rowBytes = static_cast<std::size_t>(r.width()) * 4;
  for (int y = 0; y < r.height(); ++y) std::memcpy(c.at(0, y), t.at(r.x0, r.y0 + y), rowBytes);
  return c;
}

class GlbBuilder {
 public:
  tinygltf::Model gltf;

  GlbBuilder() { gltf.buffers.emplace_back(); }

  int addView(const void* data, std::size_t bytes, int target) {
    return detail::addBufferView(gltf, data, bytes, target);
  }

  int addAccessor(int view, int componentType, int type, std::size_t count, std::vector<double> min = {},
                  std::vector<double> max = {}) {
    return detail::addAccessor(gltf, view, componentType, type, count, std::move(min), std::move(max));
  }

  int addImage(const Image& crop, const std::string& name) {
    const Bytes png = seg::encodePng(crop);
    tinygltf::Image img;
    img.name = name;
    img.mimeType = "image/png";
    img.bufferView = addView(png.data(), png.size(), 0);
    gltf.images.push_back(std::move(img));
    return static_cast<int>(gltf.images.size() - 1);
  }

  // A material for a part; `image` < 0: untextured.
  int addMaterial(const std::string& name, int image, bool fin) {
    tinygltf::Material mat;
    mat.name = name;
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.7;
    if (image >= 0) {
      if (gltf.samplers.empty()) {
        tinygltf::Sampler s;
        s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
        s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
        s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;  // the crops end at the texture's edge
        gltf.samplers.push_back(s);
      }
      tinygltf::Texture tex;
      tex.source = image;
      tex.sampler = 0;
      gltf.textures.push_back(tex);
      mat.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(gltf.textures.size() - 1);
    }
    if (fin) {
      // The fin's outline is its texture's alpha (the segmentation mask); a fin is a closed solid, so single-sided.
      mat.alphaMode = "MASK";
      mat.alphaCutoff = 0.5;
    }
    gltf.materials.push_back(std::move(mat));
    return static_cast<int>(gltf.materials.size() - 1);
  }

  // One node + mesh; UVs are remapped from the photo-size texture to the crop `r` (when textured).
  int addMeshNode(const std::string& name, const MeshData& mesh, int material, const Rect* r, int w, int h) {
    const std::size_t n = mesh.positions.size();
    std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
    for (const glm::vec3& p : mesh.positions)
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], static_cast<double>(p[c]));
        hi[c] = std::max(hi[c], static_cast<double>(p[c]));
      }
    std::vector<glm::vec3> normals(n);
    for (std::size_t i = 0; i < n; ++i) normals[i] = glm::normalize(mesh.normals[i]);  // unit within float rounding
    std::vector<glm::vec2> uvs = mesh.uvs;
    if (r)
      for (glm::vec2& uv : uvs)
        uv = glm::vec2(static_cast<float>((static_cast<double>(uv.x) * w - r->x0) / r->width()),
                       static_cast<float>((static_cast<double>(uv.y) * h - r->y0) / r->height()));

    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.material = material;
    prim.attributes["POSITION"] = addAccessor(
        addView(mesh.positions.data(), n * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
        TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n, lo, hi);
    prim.attributes["NORMAL"] =
        addAccessor(addView(normals.data(), n * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
    prim.attributes["TEXCOORD_0"] =
        addAccessor(addView(uvs.data(), n * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, n);
    prim.indices = addAccessor(addView(mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t),
                                       TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                               TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, mesh.indices.size());
    tinygltf::Mesh gm;
    gm.name = name;
    gm.primitives.push_back(std::move(prim));
    gltf.meshes.push_back(std::move(gm));

    tinygltf::Node node;
    node.name = name;
    node.mesh = static_cast<int>(gltf.meshes.size() - 1);
    gltf.nodes.push_back(std::move(node));
    return static_cast<int>(gltf.nodes.size() - 1);
  }
};

static_assert(sizeof(glm::vec3) == 12 && sizeof(glm::vec2) == 8,
              "MeshData arrays are written as tightly packed floats");

// ---------------------------------------------------------------------------------------------------------------
// Reading the GLB container and the glTF structure. Everything is checked before it is used: tinygltf 2.7.0 itself
// follows any URI, trusts bufferView ranges when it hands image bytes to the image loader, accepts a BIN chunk up
// to 8 bytes longer than the file, and does not check most indices.

std::uint32_t readU32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | static_cast<std::uint32_t>(p[1]) << 8 |
         static_cast<std::uint32_t>(p[2]) << 16 | static_cast<std::uint32_t>(p[3]) << 24;
}

struct GlbChunks {
  std::span<const std::uint8_t> json;
  std::optional<std::span<const std::uint8_t>> bin;
};

// The 12-byte GLB header at the start of `b` against the size of the whole file (b may be only its first bytes).
void checkGlbHeader(std::span<const std::uint8_t> b, std::uint64_t fileSize, const std::string& w) {
  auto fail = [&](const std::string& msg) { throw Error(ExitCode::DataErr, w + ": " + msg); };
  if (fileSize == 0) fail("the file is empty");
  if (fileSize < 12) fail("truncated: " + std::to_string(fileSize) + " bytes, shorter than the 12-byte GLB header");
  if (b.size() < 12) return;
  if (std::memcmp(b.data(), "glTF", 4) != 0)
    fail("not a glTF binary (.glb) file: the magic is " +
         quote(std::string_view(reinterpret_cast<const char*>(b.data()), 4)) + ", expected \"glTF\"");
  const std::uint32_t version = readU32(b.data() + 4);
  if (version != 2) fail("GLB version " + std::to_string(version) + " is not supported (expected 2, glTF 2.0)");
  const std::uint32_t length = readU32(b.data() + 8);
  if (length > fileSize)
    fail("truncated: the GLB header says " + std::to_string(length) + " bytes, the file has " +
         std::to_string(fileSize));
  if (length < fileSize)
    fail("the GLB header says " + std::to_string(length) + " bytes, but the file has " + std::to_string(fileSize) +
         " (data after the end)");
}

GlbChunks readGlbContainer(std::span<const std::uint8_t> b, const std::string& w) {
  auto fail = [&](const std::string& msg) { throw Error(ExitCode::DataErr, w + ": " + msg); };
  checkGlbHeader(b, b.size(), w);
  const std::uint32_t length = readU32(b.data() + 8);

  GlbChunks chunks;
  std::size_t pos = 12;
  int index = 0;
  for (; pos < length; ++index) {
    const std::string name = index == 0 ? "JSON chunk" : index == 1 ? "BIN chunk" : "chunk " + std::to_string(index);
    if (length - pos < 8)
      fail("truncated: the " + name + " header at byte " + str(pos) + " needs 8 bytes, " + str(length - pos) +
           " are left");
    const std::uint32_t chunkLength = readU32(b.data() + pos);
    const std::uint32_t type = readU32(b.data() + pos + 4);
    if (index == 0 && type != k_chunkJson) fail("the first chunk is not JSON (its type is " + hex32(type) + ")");
    if (index == 1 && type != k_chunkBin)
      fail("the second chunk is not BIN (its type is " + hex32(type) + "); a model file has a JSON chunk and at most "
           "one BIN chunk");
    if (index >= 2) fail("unexpected " + name + " (type " + hex32(type) + ") after the BIN chunk");
    const std::size_t left = length - pos - 8;
    if (chunkLength > left)
      fail(name + " length " + std::to_string(chunkLength) + " runs past the end of the file (" + str(left) +
           " bytes follow its header)");
    if (chunkLength % 4 != 0) fail(name + " length " + std::to_string(chunkLength) + " is not a multiple of 4");
    const std::span<const std::uint8_t> data = b.subspan(pos + 8, chunkLength);
    if (index == 0)
      chunks.json = data;
    else
      chunks.bin = data;
    pos += 8 + chunkLength;
  }
  if (index == 0) fail("truncated: no JSON chunk after the GLB header");
  if (chunks.json.empty()) fail("the JSON chunk is empty");
  if (chunks.json.size() > k_maxJsonChunkBytes)
    fail("the JSON chunk has " + str(chunks.json.size()) + " bytes, more than the limit of " +
         str(k_maxJsonChunkBytes));
  return chunks;
}

// Checks on the raw JSON of what tinygltf dereferences while it loads, before it gets the file: URIs (no file is
// ever opened), sizes of the top-level arrays, buffers and the bufferView ranges that image loading reads.
class JsonPrecheck {
 public:
  JsonPrecheck(const json& doc, const GlbChunks& chunks, std::string what)
      : m_doc(doc), m_chunks(chunks), m_what(std::move(what)) {}

  void run() {
    if (!m_doc.is_object()) fail("", "the JSON chunk is not a JSON object");
    for (const char* key : {"accessors", "animations", "buffers", "bufferViews", "cameras", "images", "materials",
                            "meshes", "nodes", "samplers", "scenes", "skins", "textures"}) {
      auto it = m_doc.find(key);
      if (it == m_doc.end()) continue;
      if (!it->is_array()) fail(key, "must be an array, got " + describe(*it));
      if (it->size() > k_maxGltfObjects)
        fail(key, "has " + str(it->size()) + " entries, more than the limit of " + str(k_maxGltfObjects));
      for (std::size_t i = 0; i < it->size(); ++i)
        if (!(*it)[i].is_object())
          fail(std::string(key) + "[" + str(i) + "]", "must be an object, got " + describe((*it)[i]));
    }
    const json& buffers = list("buffers");
    std::vector<std::uint64_t> bufferLength;
    for (std::size_t i = 0; i < buffers.size(); ++i) {
      const std::string w = "buffers[" + str(i) + "]";
      const json& buf = buffers[i];
      const std::uint64_t len = count(buf, "byteLength", w, 1, true);
      if (auto uri = buf.find("uri"); uri != buf.end()) {
        checkUri(*uri, w + ".uri");
      } else {
        // Only buffer 0 may be the GLB's BIN chunk (glTF 2.0 spec, "GLB-stored Buffer").
        if (i != 0) fail(w, "has no uri; only buffers[0] may refer to the BIN chunk");
        if (!m_chunks.bin) fail(w, "refers to the BIN chunk, but the file has none");
        if (len > m_chunks.bin->size())
          fail(w + ".byteLength", std::to_string(len) + " is larger than the BIN chunk (" + str(m_chunks.bin->size()) +
                                      " bytes)");
      }
      bufferLength.push_back(len);
    }
    const json& views = list("bufferViews");
    for (std::size_t i = 0; i < views.size(); ++i) {
      const std::string w = "bufferViews[" + str(i) + "]";
      const json& v = views[i];
      const std::uint64_t buffer = index(v, "buffer", w, buffers.size(), "buffers");
      const std::uint64_t offset = count(v, "byteOffset", w, 0, false);
      const std::uint64_t length = count(v, "byteLength", w, 1, true);
      const std::uint64_t size = bufferLength[buffer];
      if (offset > size || length > size - offset)
        fail(w, "bytes " + std::to_string(offset) + ".." + std::to_string(offset + length) + " run past the end of " +
                    "buffers[" + std::to_string(buffer) + "] (" + std::to_string(size) + " bytes)");
    }
    const json& images = list("images");
    for (std::size_t i = 0; i < images.size(); ++i) {
      const std::string w = "images[" + str(i) + "]";
      const json& img = images[i];
      if (auto uri = img.find("uri"); uri != img.end()) checkUri(*uri, w + ".uri");
      if (img.contains("bufferView")) index(img, "bufferView", w, views.size(), "bufferViews");
    }
  }

 private:
  const json& m_doc;
  const GlbChunks& m_chunks;
  std::string m_what;

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw Error(ExitCode::DataErr, m_what + ": " + (where.empty() ? msg : where + " " + msg));
  }

  const json& list(const char* key) const {
    static const json empty = json::array();
    auto it = m_doc.find(key);
    return it == m_doc.end() ? empty : *it;
  }

  std::uint64_t count(const json& obj, const char* key, const std::string& w, std::uint64_t min, bool required) const {
    auto it = obj.find(key);
    if (it == obj.end()) {
      if (required) fail(w + "." + key, "is missing");
      return 0;
    }
    // nlohmann parses non-negative integers as unsigned, negative ones as signed.
    const bool ok = it->is_number_unsigned() && it->get<std::uint64_t>() >= min &&
                    it->get<std::uint64_t>() <= (std::uint64_t{1} << 53);
    if (!ok) fail(w + "." + key, "must be an integer >= " + std::to_string(min) + ", got " + describe(*it));
    return it->get<std::uint64_t>();
  }

  std::uint64_t index(const json& obj, const char* key, const std::string& w, std::size_t n, const char* what) const {
    const std::uint64_t i = count(obj, key, w, 0, true);
    if (i >= n)
      fail(w + "." + key, "refers to " + std::string(what) + "[" + std::to_string(i) + "], the file has " + str(n));
    return i;
  }

  // A file we write never refers to other files; embedded data: URIs are all a reader needs.
  void checkUri(const json& uri, const std::string& w) const {
    if (!uri.is_string()) fail(w, "must be a string, got " + describe(uri));
    const std::string& s = uri.get_ref<const std::string&>();
    if (s.rfind("data:", 0) != 0) fail(w, "is " + quote(s) + ": external URIs are not allowed");
  }
};

// tinygltf callbacks: no file is ever opened (the URIs were refused above; these make sure), and images are kept as
// raw bytes for our own checked PNG decoding (tinygltf's stb_image path can be made to allocate gigabytes).
bool refuseFileExists(const std::string&, void*) { return false; }
std::string keepPath(const std::string& path, void*) { return path; }
bool refuseReadFile(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err += "external URIs are not allowed (" + path + ")\n";
  return false;
}
bool refuseWriteFile(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing files is not allowed\n";
  return false;
}
bool keepImageBytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int, const unsigned char* bytes,
                    int size, void*) {
  if (size > 0) image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

std::string firstLines(const std::string& text) {
  std::string out;
  std::size_t start = 0;
  while (start < text.size() && out.size() < 300) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) out += (out.empty() ? "" : "; ") + text.substr(start, end - start);
    start = end + 1;
  }
  if (out.size() > 300) out = out.substr(0, 300) + "...";
  return sanitizeLine(out.empty() ? "unknown error" : out);
}

tinygltf::Model loadWithTinygltf(std::span<const std::uint8_t> bytes, const std::string& w) {
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&refuseFileExists, &keepPath, &refuseReadFile, &refuseWriteFile, nullptr});
  loader.SetImageLoader(&keepImageBytes, nullptr);
  tinygltf::Model gltf;
  std::string err, warn;
  if (!loader.LoadBinaryFromMemory(&gltf, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()), "",
                                   tinygltf::REQUIRE_VERSION))
    throw Error(ExitCode::DataErr, w + ": not a valid glTF file: " + firstLines(err));
  return gltf;
}

// Every index and byte range of the loaded glTF, and the data of what a viewer would draw: the file must be one
// that any glTF reader can use safely, even though fishmodel itself rebuilds the meshes from the extras.
class GltfChecker {
 public:
  GltfChecker(const tinygltf::Model& g, std::string what) : m_g(g), m_what(std::move(what)) {}

  void run() {
    for (std::size_t i = 0; i < m_g.buffers.size(); ++i)
      if (m_g.buffers[i].data.empty()) fail("buffers[" + str(i) + "]", "is empty");
    for (std::size_t i = 0; i < m_g.bufferViews.size(); ++i) bufferView(i);
    for (std::size_t i = 0; i < m_g.accessors.size(); ++i) accessor(i);
    m_use.assign(m_g.accessors.size(), std::string());
    for (std::size_t i = 0; i < m_g.meshes.size(); ++i) mesh(i);
    for (std::size_t i = 0; i < m_g.images.size(); ++i)
      if (m_g.images[i].bufferView != -1)
        ref(m_g.images[i].bufferView, m_g.bufferViews.size(), "images[" + str(i) + "].bufferView", "bufferViews");
    for (std::size_t i = 0; i < m_g.textures.size(); ++i) {
      const std::string w = "textures[" + str(i) + "]";
      optionalRef(m_g.textures[i].source, m_g.images.size(), w + ".source", "images");
      optionalRef(m_g.textures[i].sampler, m_g.samplers.size(), w + ".sampler", "samplers");
    }
    for (std::size_t i = 0; i < m_g.materials.size(); ++i) material(i);
    nodes();
    for (std::size_t i = 0; i < m_g.skins.size(); ++i) skin(i);
    for (std::size_t i = 0; i < m_g.animations.size(); ++i) animation(i);
    for (std::size_t i = 0; i < m_g.scenes.size(); ++i) {
      const std::string w = "scenes[" + str(i) + "]";
      for (std::size_t k = 0; k < m_g.scenes[i].nodes.size(); ++k) {
        const int n = m_g.scenes[i].nodes[k];
        ref(n, m_g.nodes.size(), w + ".nodes[" + str(k) + "]", "nodes");
        if (m_parent[static_cast<std::size_t>(n)] >= 0)
          fail(w + ".nodes[" + str(k) + "]", "is nodes[" + std::to_string(n) + "], which is not a root node");
      }
    }
    optionalRef(m_g.defaultScene, m_g.scenes.size(), "scene", "scenes");
    // Data last, once every range is known to be inside its buffer.
    for (std::size_t i = 0; i < m_g.accessors.size(); ++i) accessorData(i);
  }

 private:
  const tinygltf::Model& m_g;
  std::string m_what;
  std::vector<std::string> m_use;  // per accessor: what uses it, for messages ("POSITION of meshes[0]...")
  std::vector<int> m_parent;
  std::vector<std::size_t> m_vertexCount;  // per accessor used as indices: the vertex count they index into

  [[noreturn]] void fail(const std::string& where, const std::string& msg) const {
    throw Error(ExitCode::DataErr, m_what + ": " + where + " " + msg);
  }

  void ref(int i, std::size_t n, const std::string& where, const char* what) const {
    if (i < 0 || static_cast<std::size_t>(i) >= n)
      fail(where, "refers to " + std::string(what) + "[" + std::to_string(i) + "], the file has " + str(n));
  }
  void optionalRef(int i, std::size_t n, const std::string& where, const char* what) const {
    if (i != -1) ref(i, n, where, what);
  }

  void bufferView(std::size_t i) const {
    const tinygltf::BufferView& v = m_g.bufferViews[i];
    const std::string w = "bufferViews[" + str(i) + "]";
    ref(v.buffer, m_g.buffers.size(), w + ".buffer", "buffers");
    const std::size_t size = m_g.buffers[static_cast<std::size_t>(v.buffer)].data.size();
    if (v.byteLength < 1) fail(w + ".byteLength", "must be at least 1");
    if (v.byteOffset > size || v.byteLength > size - v.byteOffset)
      fail(w, "bytes " + str(v.byteOffset) + "+" + str(v.byteLength) + " run past the end of buffers[" +
                  std::to_string(v.buffer) + "] (" + str(size) + " bytes)");
    if (v.byteStride != 0 && (v.byteStride < 4 || v.byteStride > 252 || v.byteStride % 4 != 0))
      fail(w + ".byteStride", "must be a multiple of 4 in 4..252, got " + str(v.byteStride));
  }

  static int componentSize(int type) {
    switch (type) {
      case TINYGLTF_COMPONENT_TYPE_BYTE:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
        return 1;
      case TINYGLTF_COMPONENT_TYPE_SHORT:
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
        return 2;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
      case TINYGLTF_COMPONENT_TYPE_FLOAT:
        return 4;
      default:
        return 0;  // INT (5124) is not a glTF 2.0 component type
    }
  }

  void accessor(std::size_t i) const {
    const tinygltf::Accessor& a = m_g.accessors[i];
    const std::string w = "accessors[" + str(i) + "]";
    if (a.sparse.isSparse) fail(w, "is sparse (not supported)");
    if (a.bufferView == -1) fail(w, "has no bufferView (not supported)");
    ref(a.bufferView, m_g.bufferViews.size(), w + ".bufferView", "bufferViews");
    const int cs = componentSize(a.componentType);
    if (cs == 0) fail(w + ".componentType", "is not a glTF component type: " + std::to_string(a.componentType));
    const int nc = tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type));
    if (nc <= 0) fail(w + ".type", "is not a glTF accessor type");
    if (nc >= 4 && a.type != TINYGLTF_TYPE_VEC4 && cs < 4)
      fail(w, "is a matrix of 8- or 16-bit components (not supported)");
    if (a.count < 1) fail(w + ".count", "must be at least 1");
    const tinygltf::BufferView& v = m_g.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::size_t elem = static_cast<std::size_t>(cs) * static_cast<std::size_t>(nc);
    const std::size_t stride = v.byteStride ? v.byteStride : elem;
    if (stride < elem) fail(w, "elements (" + str(elem) + " bytes) are larger than the bufferView's byteStride");
    if ((v.byteOffset + a.byteOffset) % static_cast<std::size_t>(cs) != 0 || stride % static_cast<std::size_t>(cs) != 0)
      fail(w, "is not aligned to its " + std::to_string(cs) + "-byte components");
    if (a.byteOffset > v.byteLength || elem > v.byteLength - a.byteOffset ||
        a.count - 1 > (v.byteLength - a.byteOffset - elem) / stride)
      fail(w, "(" + str(a.count) + " elements from byte " + str(a.byteOffset) + ") runs past the end of bufferViews[" +
                  std::to_string(a.bufferView) + "] (" + str(v.byteLength) + " bytes)");
    for (const auto* mm : {&a.minValues, &a.maxValues}) {
      const char* name = mm == &a.minValues ? ".min" : ".max";
      if (!mm->empty() && mm->size() != static_cast<std::size_t>(nc))
        fail(w + name, "has " + str(mm->size()) + " values, expected " + std::to_string(nc));
      for (double d : *mm)
        if (!std::isfinite(d)) fail(w + name, "has a non-finite value");
    }
  }

  const tinygltf::Accessor& attribute(int index, const std::string& where, const std::string& use) {
    ref(index, m_g.accessors.size(), where, "accessors");
    if (m_use[static_cast<std::size_t>(index)].empty()) m_use[static_cast<std::size_t>(index)] = use;
    return m_g.accessors[static_cast<std::size_t>(index)];
  }

  void mesh(std::size_t i) {
    const tinygltf::Mesh& mesh = m_g.meshes[i];
    const std::string wm = "meshes[" + str(i) + "]";
    if (mesh.primitives.empty()) fail(wm, "has no primitives");
    const std::size_t targets = mesh.primitives[0].targets.size();
    for (std::size_t j = 0; j < mesh.primitives.size(); ++j) {
      const tinygltf::Primitive& p = mesh.primitives[j];
      const std::string w = wm + ".primitives[" + str(j) + "]";
      if (p.mode < -1 || p.mode > TINYGLTF_MODE_TRIANGLE_FAN) fail(w + ".mode", "is not a glTF primitive mode");
      optionalRef(p.material, m_g.materials.size(), w + ".material", "materials");
      auto pos = p.attributes.find("POSITION");
      if (pos == p.attributes.end()) fail(w + ".attributes", "has no POSITION");
      const tinygltf::Accessor& pa = attribute(pos->second, w + ".attributes.POSITION", "POSITION of " + w);
      if (pa.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || pa.type != TINYGLTF_TYPE_VEC3)
        fail(w + ".attributes.POSITION", "must be a float VEC3 accessor");
      if (pa.minValues.size() != 3 || pa.maxValues.size() != 3)
        fail(w + ".attributes.POSITION", "accessor must have min and max (glTF 2.0 requires them)");
      const std::size_t vertices = pa.count;
      for (const auto& [name, index] : p.attributes) {
        const std::string wa = w + ".attributes." + name;
        const tinygltf::Accessor& a = attribute(index, wa, name + " of " + w);
        if (a.count != vertices)
          fail(wa, "has " + str(a.count) + " elements, POSITION has " + str(vertices));
        const bool isFloat = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
        if (name == "NORMAL" && !(isFloat && a.type == TINYGLTF_TYPE_VEC3)) fail(wa, "must be a float VEC3 accessor");
        if (name.rfind("TEXCOORD_", 0) == 0 &&
            !(a.type == TINYGLTF_TYPE_VEC2 &&
              (isFloat || (a.normalized && (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                                            a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)))))
          fail(wa, "must be a VEC2 accessor of floats or normalized unsigned bytes/shorts");
      }
      if (p.indices != -1) {
        const std::string wi = w + ".indices";
        const tinygltf::Accessor& a = attribute(p.indices, wi, "indices of " + w);
        if (a.type != TINYGLTF_TYPE_SCALAR || a.normalized ||
            !(a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
              a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
              a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
          fail(wi, "must be a SCALAR accessor of unsigned bytes, shorts or ints");
        if ((p.mode == -1 || p.mode == TINYGLTF_MODE_TRIANGLES) && a.count % 3 != 0)
          fail(wi, "has " + str(a.count) + " indices, not a multiple of 3 for triangles");
        m_vertexCount.resize(m_g.accessors.size(), SIZE_MAX);
        std::size_t& limit = m_vertexCount[static_cast<std::size_t>(p.indices)];
        limit = std::min(limit, vertices);
      }
      if (p.targets.size() != targets)
        fail(w + ".targets", "has " + str(p.targets.size()) + " morph targets, primitives[0] has " + str(targets));
      for (std::size_t t = 0; t < p.targets.size(); ++t)
        for (const auto& [name, index] : p.targets[t]) {
          const std::string wt = w + ".targets[" + str(t) + "]." + name;
          const tinygltf::Accessor& a = attribute(index, wt, "morph target " + name + " of " + w);
          if (a.count != vertices) fail(wt, "has " + str(a.count) + " elements, POSITION has " + str(vertices));
        }
    }
    if (!mesh.weights.empty() && mesh.weights.size() != targets)
      fail(wm + ".weights", "has " + str(mesh.weights.size()) + " values for " + str(targets) + " morph targets");
    for (double d : mesh.weights)
      if (!std::isfinite(d)) fail(wm + ".weights", "has a non-finite value");
    if (mesh.extras.IsObject() && mesh.extras.Has("targetNames")) {
      const tinygltf::Value& names = mesh.extras.Get("targetNames");
      if (!names.IsArray() || names.ArrayLen() != targets)
        fail(wm + ".extras.targetNames", "must be an array of " + str(targets) + " names, one per morph target");
      for (std::size_t k = 0; k < names.ArrayLen(); ++k)
        if (!names.Get(static_cast<int>(k)).IsString()) fail(wm + ".extras.targetNames", "must hold strings");
    }
  }

  void material(std::size_t i) const {
    const tinygltf::Material& m = m_g.materials[i];
    const std::string w = "materials[" + str(i) + "]";
    const std::size_t n = m_g.textures.size();
    optionalRef(m.pbrMetallicRoughness.baseColorTexture.index, n, w + ".pbrMetallicRoughness.baseColorTexture.index",
                "textures");
    optionalRef(m.pbrMetallicRoughness.metallicRoughnessTexture.index, n,
                w + ".pbrMetallicRoughness.metallicRoughnessTexture.index", "textures");
    optionalRef(m.normalTexture.index, n, w + ".normalTexture.index", "textures");
    optionalRef(m.occlusionTexture.index, n, w + ".occlusionTexture.index", "textures");
    optionalRef(m.emissiveTexture.index, n, w + ".emissiveTexture.index", "textures");
  }

  void nodes() {
    const std::size_t n = m_g.nodes.size();
    m_parent.assign(n, -1);
    for (std::size_t i = 0; i < n; ++i) {
      const tinygltf::Node& node = m_g.nodes[i];
      const std::string w = "nodes[" + str(i) + "]";
      optionalRef(node.mesh, m_g.meshes.size(), w + ".mesh", "meshes");
      optionalRef(node.skin, m_g.skins.size(), w + ".skin", "skins");
      optionalRef(node.camera, m_g.cameras.size(), w + ".camera", "cameras");
      for (std::size_t k = 0; k < node.children.size(); ++k) {
        const int c = node.children[k];
        const std::string wc = w + ".children[" + str(k) + "]";
        ref(c, n, wc, "nodes");
        int& parent = m_parent[static_cast<std::size_t>(c)];
        if (parent != -1) fail(wc, "is nodes[" + std::to_string(c) + "], which already has a parent");
        parent = static_cast<int>(i);
      }
      auto finiteList = [&](const std::vector<double>& v, std::initializer_list<std::size_t> sizes, const char* name) {
        if (std::find(sizes.begin(), sizes.end(), v.size()) == sizes.end())
          fail(w + "." + name, "has " + str(v.size()) + " values");
        for (double d : v)
          if (!std::isfinite(d)) fail(w + "." + name, "has a non-finite value");
      };
      finiteList(node.matrix, {0, 16}, "matrix");
      finiteList(node.rotation, {0, 4}, "rotation");
      finiteList(node.scale, {0, 3}, "scale");
      finiteList(node.translation, {0, 3}, "translation");
      if (!node.weights.empty()) {
        const std::size_t targets =
            node.mesh >= 0 && !m_g.meshes[static_cast<std::size_t>(node.mesh)].primitives.empty()
                ? m_g.meshes[static_cast<std::size_t>(node.mesh)].primitives[0].targets.size()
                : 0;
        if (node.weights.size() != targets)
          fail(w + ".weights", "has " + str(node.weights.size()) + " values for " + str(targets) + " morph targets");
        finiteList(node.weights, {node.weights.size()}, "weights");
      }
    }
    // With at most one parent each, a cycle is a chain of parents that never reaches a root.
    for (std::size_t i = 0; i < n; ++i) {
      int p = m_parent[i];
      for (std::size_t steps = 0; p != -1; ++steps) {
        if (steps > n || static_cast<std::size_t>(p) == i)
          fail("nodes[" + str(i) + "]", "is its own ancestor (the node hierarchy has a cycle)");
        p = m_parent[static_cast<std::size_t>(p)];
      }
    }
  }

  void skin(std::size_t i) const {
    const tinygltf::Skin& s = m_g.skins[i];
    const std::string w = "skins[" + str(i) + "]";
    optionalRef(s.inverseBindMatrices, m_g.accessors.size(), w + ".inverseBindMatrices", "accessors");
    optionalRef(s.skeleton, m_g.nodes.size(), w + ".skeleton", "nodes");
    for (std::size_t k = 0; k < s.joints.size(); ++k)
      ref(s.joints[k], m_g.nodes.size(), w + ".joints[" + str(k) + "]", "nodes");
  }

  void animation(std::size_t i) const {
    const tinygltf::Animation& a = m_g.animations[i];
    const std::string w = "animations[" + str(i) + "]";
    for (std::size_t k = 0; k < a.samplers.size(); ++k) {
      ref(a.samplers[k].input, m_g.accessors.size(), w + ".samplers[" + str(k) + "].input", "accessors");
      ref(a.samplers[k].output, m_g.accessors.size(), w + ".samplers[" + str(k) + "].output", "accessors");
    }
    for (std::size_t k = 0; k < a.channels.size(); ++k) {
      ref(a.channels[k].sampler, a.samplers.size(), w + ".channels[" + str(k) + "].sampler", "samplers");
      optionalRef(a.channels[k].target_node, m_g.nodes.size(), w + ".channels[" + str(k) + "].target.node", "nodes");
    }
  }

  // Float data must be finite (a NaN position poisons every bounding box and normal downstream); indices must
  // stay inside the vertices of the primitives that use them.
  void accessorData(std::size_t i) const {
    const tinygltf::Accessor& a = m_g.accessors[i];
    const bool isIndices = i < m_vertexCount.size() && m_vertexCount[i] != SIZE_MAX;
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT && !isIndices) return;
    const tinygltf::BufferView& v = m_g.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::uint8_t* base =
        m_g.buffers[static_cast<std::size_t>(v.buffer)].data.data() + v.byteOffset + a.byteOffset;
    const int cs = componentSize(a.componentType);
    const auto nc = static_cast<std::size_t>(tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)));
    const std::size_t stride = v.byteStride ? v.byteStride : nc * static_cast<std::size_t>(cs);
    const std::string w = "accessors[" + str(i) + "]" + (m_use[i].empty() ? "" : " (" + m_use[i] + ")");
    for (std::size_t e = 0; e < a.count; ++e) {
      const std::uint8_t* p = base + e * stride;
      if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) {
        for (std::size_t c = 0; c < nc; ++c) {
          float f;
          std::memcpy(&f, p + c * 4, 4);
          if (!std::isfinite(f))
            fail(w, "has " + std::string(std::isnan(f) ? "NaN" : "an infinite value") + " at element " + str(e));
        }
      }
      if (isIndices) {
        std::uint32_t index = 0;
        if (cs == 1) {
          index = *p;
        } else if (cs == 2) {
          std::uint16_t s;
          std::memcpy(&s, p, 2);
          index = s;
        } else {
          std::memcpy(&index, p, 4);
        }
        if (index >= m_vertexCount[i])
          fail(w, "index " + std::to_string(index) + " at element " + str(e) + " is past the " + str(m_vertexCount[i]) +
                      " vertices");
      }
    }
  }
};


// ---------------------------------------------------------------------------------------------------------------
// A file that another program wrote (Blender's exporter, with the parameters kept in the scene's extras): its
// meshes must be the ones the parameters make, since fishmodel rebuilds every mesh from them and an edit made
// there would be lost without a word. Each part's mesh node (by name: "body", "eye", "eye_twin", each fin and its
// "_twin") must be there, and its vertices, placed by the node transforms from the scene root, must be ours placed
// by our root (detail::setViewerFrame) as sets of points: every vertex of either within kMeshTolerance of one of the
// other (exporters reorder, split and merge vertices). A part missing, renamed or moved is refused (DataErr).

glm::dmat4 nodeMatrix(const tinygltf::Node& n) {
  if (n.matrix.size() == 16) {
    glm::dmat4 m(1.0);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[static_cast<std::size_t>(c * 4 + r)];
    return m;
  }
  glm::dmat4 t(1.0), r(1.0), sc(1.0);
  if (n.translation.size() == 3) t = glm::translate(glm::dmat4(1.0), {n.translation[0], n.translation[1], n.translation[2]});
  if (n.rotation.size() == 4)
    r = glm::mat4_cast(glm::normalize(glm::dquat(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2])));
  if (n.scale.size() == 3) sc = glm::scale(glm::dmat4(1.0), {n.scale[0], n.scale[1], n.scale[2]});
  return t * r * sc;
}

// The POSITION data of a mesh's primitives, placed by `world`; false when one is not float VEC3.
constexpr std::size_t kMaxPlacedVertices = 4'000'000;

bool placedPositions(const tinygltf::Model& g, const tinygltf::Mesh& mesh, const glm::dmat4& world,
                     std::vector<glm::dvec3>& out, std::size_t room) {
  for (const tinygltf::Primitive& prim : mesh.primitives) {
    const auto it = prim.attributes.find("POSITION");
    if (it == prim.attributes.end()) return false;
    const tinygltf::Accessor& a = g.accessors[static_cast<std::size_t>(it->second)];
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || a.type != TINYGLTF_TYPE_VEC3 || a.bufferView < 0 ||
        a.sparse.isSparse)
      return false;
    const tinygltf::BufferView& v = g.bufferViews[static_cast<std::size_t>(a.bufferView)];
    const std::vector<unsigned char>& data = g.buffers[static_cast<std::size_t>(v.buffer)].data;
    const std::size_t stride = v.byteStride ? v.byteStride : 12;
    const std::size_t start = v.byteOffset + a.byteOffset;
    if (a.count > 0 && (start + (a.count - 1) * stride + 12 > data.size() || start + (a.count - 1) * stride + 12 >
                                                                                  v.byteOffset + v.byteLength))
      return false;
    if (a.count > room) throw Error(ExitCode::DataErr, "the scene places more than " + str(kMaxPlacedVertices) +
                                                       " vertices, far more than any fishmodel model has");
    room -= a.count;
    for (std::size_t i = 0; i < a.count; ++i) {
      float f[3];
      std::memcpy(f, data.data() + start + i * stride, sizeof f);
      out.push_back(glm::dvec3(world * glm::dvec4(f[0], f[1], f[2], 1.0)));
    }
  }
  return true;
}

// How many points of `a` lie farther than tol from every point of `b` (a hash grid of cell tol over b).
std::size_t unmatched(const std::vector<glm::dvec3>& a, const std::vector<glm::dvec3>& b, double tol) {
  struct Key {
    long long x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct Hash {
    std::size_t operator()(const Key& k) const {  // unsigned: wraps, never overflows
      return static_cast<std::size_t>(static_cast<std::uint64_t>(k.x) * 73856093u ^
                                      static_cast<std::uint64_t>(k.y) * 19349663u ^
                                      static_cast<std::uint64_t>(k.z) * 83492791u);
    }
  };
  auto key = [&](const glm::dvec3& p) {
    return Key{static_cast<long long>(std::floor(p.x / tol)), static_cast<long long>(std::floor(p.y / tol)),
               static_cast<long long>(std::floor(p.z / tol))};
  };
  // A cell index must fit a long long: a point farther out (or not finite) matches nothing.
  auto inRange = [&](const glm::dvec3& p) {
    const double lim = 1e15 * tol;
    return std::abs(p.x) < lim && std::abs(p.y) < lim && std::abs(p.z) < lim;  // false for NaN too
  };
  std::unordered_map<Key, std::vector<std::size_t>, Hash> grid;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (inRange(b[i])) grid[key(b[i])].push_back(i);
  std::size_t count = 0;
  for (const glm::dvec3& p : a) {
    if (!inRange(p)) {
      ++count;
      continue;
    }
    const Key k = key(p);
    bool found = false;
    for (long long dx = -1; dx <= 1 && !found; ++dx)
      for (long long dy = -1; dy <= 1 && !found; ++dy)
        for (long long dz = -1; dz <= 1 && !found; ++dz) {
          const auto cell = grid.find(Key{k.x + dx, k.y + dy, k.z + dz});
          if (cell == grid.end()) continue;
          for (const std::size_t j : cell->second)
            if (glm::length(b[j] - p) <= tol) {
              found = true;
              break;
            }
        }
    if (!found) ++count;
  }
  return count;
}

void checkMeshesMatchParameters(const tinygltf::Model& g, const FishModel& model, const std::string& w) {
  // Ours, by node name, placed by our root.
  std::vector<std::pair<std::string, const MeshData*>> parts;
  const MeshData body = bodyMesh(model);
  const std::vector<FinMesh> fins = finMeshes(model);
  const std::vector<MeshData> eyes = eyeMeshes(model);
  parts.push_back({"body", &body});
  for (std::size_t e = 0; e < eyes.size(); ++e) parts.push_back({e == 0 ? "eye" : "eye_twin", &eyes[e]});
  for (const FinMesh& f : fins)
    if (!f.mesh.positions.empty())
      parts.push_back({std::string(partName(model.fins[static_cast<std::size_t>(f.fin)].kind)) + (f.twin ? "_twin" : ""),
                       &f.mesh});
  tinygltf::Node root;
  detail::setViewerFrame(root, model);
  const glm::dmat4 ourRoot = nodeMatrix(root);
  const double tol = kMeshTolerance * model.params.lengthMetres;

  // Theirs: every mesh node of the default scene (or scene 0) with its world matrix.
  std::unordered_map<std::string, std::vector<glm::dvec3>> theirs;
  std::vector<std::pair<int, glm::dmat4>> stack;
  const int sceneIndex = g.defaultScene >= 0 ? g.defaultScene : 0;
  if (static_cast<std::size_t>(sceneIndex) < g.scenes.size())
    for (const int n : g.scenes[static_cast<std::size_t>(sceneIndex)].nodes) stack.push_back({n, glm::dmat4(1.0)});
  std::size_t visited = 0, placed = 0;
  while (!stack.empty() && visited++ < g.nodes.size() * 4 + 16) {  // the checker refused cycles; a bound anyway
    const auto [n, parent] = stack.back();
    stack.pop_back();
    const tinygltf::Node& node = g.nodes[static_cast<std::size_t>(n)];
    const glm::dmat4 world = parent * nodeMatrix(node);
    if (node.mesh >= 0) {
      std::vector<glm::dvec3>& pts = theirs[node.name];
      const std::size_t before = pts.size();
      bool ok = false;
      try {
        ok = placedPositions(g, g.meshes[static_cast<std::size_t>(node.mesh)], world, pts, kMaxPlacedVertices - placed);
      } catch (const Error& e) {
        throw Error(ExitCode::DataErr, w + ": " + e.what());
      }
      if (!ok)
        throw Error(ExitCode::DataErr, w + ": the mesh of node \"" + sanitizeLine(node.name) +
                                           "\" has no float positions (edited in another program?)");
      placed += pts.size() - before;
    }
    for (const int c : node.children) stack.push_back({c, world});
  }
  for (const auto& [name, mesh] : parts) {
    const auto it = theirs.find(name);
    if (it == theirs.end())
      throw Error(ExitCode::DataErr,
                  w + ": the " + name + " mesh is missing (renamed or deleted in another program?); fishmodel rebuilds "
                      "every mesh from the model's parameters, so the file must keep each part as it wrote it");
    std::vector<glm::dvec3> ours;
    ours.reserve(mesh->positions.size());
    for (const glm::vec3& p : mesh->positions) ours.push_back(glm::dvec3(ourRoot * glm::dvec4(glm::dvec3(p), 1.0)));
    const std::size_t moved = unmatched(it->second, ours, tol) + unmatched(ours, it->second, tol);
    if (moved > 0)
      throw Error(ExitCode::DataErr,
                  w + ": the " + name + " mesh was edited in another program (" + str(moved) +
                      " vertices not where the model's parameters put them); fishmodel rebuilds every mesh from the "
                      "parameters, so geometry edits cannot be kept: change the shape in fishmodel, or import the "
                      "file as a plain mesh");
  }
}

FishModel decodeChecked(std::span<const std::uint8_t> bytes, const std::string& w) {
  if (bytes.size() > kMaxModelFileBytes)
    throw Error(ExitCode::DataErr, w + ": " + str(bytes.size()) + " bytes, larger than the limit of " +
                                       str(kMaxModelFileBytes) + " bytes for a model file");
  const GlbChunks chunks = readGlbContainer(bytes, w);
  json doc;
  detail::JsonParseError perr;
  const std::string_view text(reinterpret_cast<const char*>(chunks.json.data()), chunks.json.size());
  if (!detail::parseJsonTracked(text, doc, perr, k_jsonLimits))
    throw Error(ExitCode::DataErr, w + ": the JSON chunk is not valid JSON" +
                                       (perr.where.empty() ? "" : " at " + perr.where) + ": " + perr.message);
  JsonPrecheck(doc, chunks, w).run();
  const tinygltf::Model gltf = loadWithTinygltf(bytes, w);
  GltfChecker(gltf, w).run();

  // Our data, read from our own parse of the JSON (tinygltf's copy of "extras" drops empty arrays and nulls).
  // asset.extras.fishmodel, else the default scene's extras.fishmodel (the copy that Blender's importer and exporter
  // keep: a model re-exported from Blender with Include > Custom Properties has only that one).
  auto fishmodelOf = [](const json& holder) -> const json* {
    if (!holder.is_object()) return nullptr;
    const auto extras = holder.find("extras");
    if (extras == holder.end() || !extras->is_object()) return nullptr;
    const auto it = extras->find("fishmodel");
    return it == extras->end() ? nullptr : &*it;
  };
  const json* fm = nullptr;
  std::string root = k_root;
  if (auto asset = doc.find("asset"); asset != doc.end()) fm = fishmodelOf(*asset);
  const std::size_t scene = gltf.defaultScene >= 0 ? static_cast<std::size_t>(gltf.defaultScene) : 0;
  if (!fm && scene < gltf.scenes.size()) {
    fm = fishmodelOf(doc["scenes"][scene]);
    root = "scenes[" + str(scene) + "].extras.fishmodel";
  }
  if (!fm)
    throw Error(ExitCode::DataErr, w + ": not a fishmodel file: asset.extras.fishmodel is missing (and no scene "
                                       "holds it: re-exported from Blender, tick Include > Custom Properties)");

  // Our own files' meshes are made from the parameters; another program's (a Blender re-export) may have reordered
  // the images and edited the meshes.
  const bool ours = gltf.asset.generator.rfind("fishmodel", 0) == 0;
  FishModel model = ModelReader(w, ExitCode::DataErr, ImageSource{&gltf, !ours}).read(*fm, root);
  if (!ours) checkMeshesMatchParameters(gltf, model, w);
  return model;
}

}  // namespace

void checkModelTextureBudget(int width, int height, std::size_t textures, const std::string& what) {
  if (!textureBudgetFits(width, height, textures))
    throw Error(ExitCode::DataErr, what + ": " + textureBudgetMessage(width, height, textures));
}

std::vector<std::uint8_t> encodeModelGlb(const FishModel& model, const MeshData& body,
                                         const std::vector<FinMesh>& fins) {
  const int w = model.photoWidth, h = model.photoHeight;
  std::size_t textures = model.bodyTexture.empty() ? 0 : 1;
  for (const FinModel& f : model.fins) textures += f.texture.empty() ? 0 : 1;
  checkModelTextureBudget(w, h, textures, "cannot save model");
  checkTexture(model, model.bodyTexture, "the body");
  for (const FinModel& f : model.fins) checkTexture(model, f.texture, "the " + std::string(partName(f.kind)) + " fin");
  checkMesh(body, "the body");
  for (const FinMesh& fm : fins) checkMesh(fm.mesh, "a " + std::string(partName(fm.kind)) + " fin");
  const std::vector<std::size_t> owner = matchFinMeshes(model, fins);

  // Colours under the transparent texels (already so for built models: the fill is idempotent).
  Image bodyTexture = model.bodyTexture;
  fillTransparentColors(bodyTexture);
  std::vector<Image> finTextures;
  for (const FinModel& f : model.fins) {
    finTextures.push_back(f.texture);
    fillTransparentColors(finTextures.back());
  }
  const std::vector<MeshData> eyes = eyeMeshes(model);
  for (const MeshData& e : eyes) checkMesh(e, "an eye");

  // Crop rectangles: every non-zero texel, every texel a UV can sample, one texel of zeros around that.
  auto cropFor = [&](const Image& tex, const std::vector<const MeshData*>& meshes) {
    Rect r = nonZeroBounds(tex);
    for (const MeshData* m : meshes) addUvBounds(r, *m, w, h);
    if (r.empty()) return Rect{0, 0, 1, 1};
    return Rect{std::max(r.x0 - 1, 0), std::max(r.y0 - 1, 0), std::min(r.x1 + 1, w), std::min(r.y1 + 1, h)};
  };

  GlbBuilder b;
  StoredTexture bodyTex;
  std::vector<StoredTexture> finTex(model.fins.size());
  if (!bodyTexture.empty()) {
    std::vector<const MeshData*> users = {&body};  // the body and the eyes
    for (const MeshData& e : eyes) users.push_back(&e);
    bodyTex.rect = cropFor(bodyTexture, users);
    bodyTex.image = b.addImage(cropImage(bodyTexture, bodyTex.rect), "body");
  }
  for (std::size_t i = 0; i < model.fins.size(); ++i) {
    const FinModel& f = model.fins[i];
    const Image& texture = finTextures[i];
    if (texture.empty()) continue;
    std::vector<const MeshData*> users;  // the fin's mesh and its twin's
    for (std::size_t k = 0; k < fins.size(); ++k)
      if (owner[k] == i) users.push_back(&fins[k].mesh);
    finTex[i].rect = cropFor(texture, users);
    finTex[i].image = b.addImage(cropImage(texture, finTex[i].rect), std::string(partName(f.kind)));
  }

  // Every parameter, checked by the loader's own reader before anything is written.
  const json extras = extrasJson(model, bodyTex, finTex);
  ModelReader("cannot save model", ExitCode::Software, ImageSource{}).read(extras);

  std::vector<int> children;
  if (!body.positions.empty()) {
    const int mat = b.addMaterial("body", bodyTex.image, false);
    children.push_back(b.addMeshNode("body", body, mat, bodyTex.image >= 0 ? &bodyTex.rect : nullptr, w, h));
    // The eyes share the body's material: their UVs point at the eye in the body texture.
    for (std::size_t e = 0; e < eyes.size(); ++e)
      children.push_back(b.addMeshNode(e == 0 ? "eye" : "eye_twin", eyes[e], mat,
                                       bodyTex.image >= 0 ? &bodyTex.rect : nullptr, w, h));
  }
  std::vector<int> finMaterial(model.fins.size(), -1);
  for (std::size_t k = 0; k < fins.size(); ++k) {
    if (fins[k].mesh.positions.empty()) continue;
    const std::size_t i = owner[k];
    const std::string name(partName(model.fins[i].kind));
    if (finMaterial[i] < 0) finMaterial[i] = b.addMaterial(name, finTex[i].image, true);
    children.push_back(b.addMeshNode(name + (fins[k].twin ? "_twin" : ""), fins[k].mesh, finMaterial[i],
                                     finTex[i].image >= 0 ? &finTex[i].rect : nullptr, w, h));
  }

  // Root: the viewer convention (detail::setViewerFrame); the meshes below stay in photo pixels.
  tinygltf::Node root;
  root.name = "fish";
  root.children = children;
  if (!children.empty()) detail::setViewerFrame(root, model);
  b.gltf.nodes.push_back(std::move(root));
  tinygltf::Scene scene;
  scene.name = "fish scene";  // not the root node's name (three.js would rename the node "fish_1")
  scene.nodes = {static_cast<int>(b.gltf.nodes.size() - 1)};
  {
    // The same parameters again where Blender keeps them (a scene's extras become the scene's custom properties,
    // exported again with Include > Custom Properties); the loader reads asset.extras first.
    tinygltf::Value::Object sceneExtras;
    sceneExtras.emplace("fishmodel", toValue(extras));
    scene.extras = tinygltf::Value(std::move(sceneExtras));
  }
  b.gltf.scenes.push_back(std::move(scene));
  b.gltf.defaultScene = 0;
  if (b.gltf.buffers[0].data.empty()) b.gltf.buffers.clear();  // no meshes, no images: no BIN chunk
  while (!b.gltf.buffers.empty() && b.gltf.buffers[0].data.size() % 4 != 0) b.gltf.buffers[0].data.push_back(0);

  b.gltf.asset.version = "2.0";
  b.gltf.asset.generator = "fishmodel " FISHMODEL_VERSION;
  tinygltf::Value::Object assetExtras;
  assetExtras.emplace("fishmodel", toValue(extras));
  b.gltf.asset.extras = tinygltf::Value(std::move(assetExtras));

  // To memory, never through tinygltf's file writer (it writes in place and ignores write errors).
  tinygltf::TinyGLTF writer;
  std::ostringstream out(std::ios::binary);
  if (!writer.WriteGltfSceneToStream(&b.gltf, out, /*prettyPrint=*/false, /*writeBinary=*/true) || !out)
    cannotSave("tinygltf could not serialize it");
  const std::string s = out.str();
  return Bytes(s.begin(), s.end());
}

FishModel decodeModelGlb(std::span<const std::uint8_t> bytes, const std::string& what) {
  const std::string w = sanitizeLine(what);
  try {
    return decodeChecked(bytes, w);
  } catch (const Error& e) {
    if (e.code() == ExitCode::DataErr) throw;
    throw Error(ExitCode::DataErr, sanitizeLine(e.what()));
  } catch (const std::bad_alloc&) {
    throw Error(ExitCode::DataErr, w + ": out of memory while loading (the file asks for more than is available)");
  } catch (const std::exception& e) {
    // tinygltf and nlohmann may throw (std::out_of_range, json::exception, ...): never past this boundary.
    throw Error(ExitCode::DataErr, w + ": cannot be loaded: " + detail::stripJsonId(e.what()));
  }
}

void saveModel(const FishModel& model, const MeshData& body, const std::vector<FinMesh>& fins,
               const std::filesystem::path& path) {
  writeFileAtomic(path, encodeModelGlb(model, body, fins));
}

void saveModel(const FishModel& model, const std::filesystem::path& path) {
  saveModel(model, bodyMesh(model), finMeshes(model), path);
}

FishModel loadModel(const std::filesystem::path& path) {
  const std::string what = sanitizeLine(displayPath(path));
  // The GLB header decides before the rest of the file is read.
  const std::string bytes = readFileLimited(path, kMaxModelFileBytes, [&](std::string_view prefix, std::uint64_t size) {
    checkGlbHeader(std::span(reinterpret_cast<const std::uint8_t*>(prefix.data()), prefix.size()), size, what);
  });
  return decodeModelGlb(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()),
                        displayPath(path));
}

}  // namespace fish::io
