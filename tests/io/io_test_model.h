#pragma once
// Models for the model-file tests: a synthetic segmented project that fish::buildModel turns into a model with a
// body and three fins (one of them paired), a hand-made model with awkward values, and helpers that take a .glb
// apart and put it back together so tests can break one thing at a time.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <glm/geometric.hpp>
#include <nlohmann/json.hpp>

#include "geom/contour.h"
#include "geom/fish_model.h"
#include "geom/model_builder.h"
#include "geom/project.h"

namespace fish::io::test {

inline Mask maskWhere(int w, int h, const std::function<bool(double, double)>& inside) {
  Mask m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.set(x, y, inside(x, y));
  return m;
}

// Signed side of p relative to the line a->b (photo frame).
inline double side(double ax, double ay, double bx, double by, double px, double py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}
inline bool inTriangle(double x, double y, double ax, double ay, double bx, double by, double cx, double cy) {
  const double d1 = side(ax, ay, bx, by, x, y), d2 = side(bx, by, cx, cy, x, y), d3 = side(cx, cy, ax, ay, x, y);
  return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

inline void setSegmented(Project& p, Part part, const Mask& m) {
  PartState& s = p.part(part);
  s.mask = m;
  s.contour = traceOuterContour(m);
  s.texture = Image(m.width, m.height, 4);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (m.at(x, y)) {
        std::uint8_t* t = s.texture.at(x, y);
        const std::uint8_t* c = p.photo.at(x, y);
        t[0] = c[0];
        t[1] = c[1];
        t[2] = c[2];
        t[3] = 255;
      }
}

// A 160x80 photo with an elliptical body (centre (80, 40), radii 55 x 18, facing right), a triangular dorsal fin
// on its back, a caudal fin at the tail and a pectoral fin on the flank (paired: it gets a twin).
inline Project makeFishProject() {
  constexpr int w = 160, h = 80;
  Project p;
  p.photoPath = "synthetic.png";
  p.photo = Image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* px = p.photo.at(x, y);
      px[0] = static_cast<std::uint8_t>(40 + x);
      px[1] = static_cast<std::uint8_t>(60 + 2 * y);
      px[2] = static_cast<std::uint8_t>((x * 7 + y * 13) & 255);
    }
  auto inBody = [](double x, double y) {
    const double u = (x - 80) / 55.0, v = (y - 40) / 18.0;
    return u * u + v * v <= 1.0;
  };
  auto inPectoral = [](double x, double y) {
    const double u = (x - 108) / 9.0, v = (y - 45) / 4.5;
    return u * u + v * v <= 1.0;
  };
  setSegmented(p, Part::Body, maskWhere(w, h, [&](double x, double y) { return inBody(x, y) && !inPectoral(x, y); }));
  setSegmented(p, Part::Pectoral, maskWhere(w, h, inPectoral));
  setSegmented(p, Part::Dorsal, maskWhere(w, h, [&](double x, double y) {
                 return !inBody(x, y) && inTriangle(x, y, 62, 26, 100, 26, 72, 6);
               }));
  setSegmented(p, Part::Caudal, maskWhere(w, h, [&](double x, double y) {
                 return !inBody(x, y) && inTriangle(x, y, 30, 40, 8, 18, 8, 62);
               }));
  return p;
}

inline FishModel makeBuiltModel() {
  FishModel m = buildModel(makeFishProject(), ModelParams{});
  // Values a user would set, including ones that do not print short.
  m.params.headRight = true;
  m.params.tiltDegrees = 1.0 / 3.0;
  for (FinModel& f : m.fins) {
    f.settings.along = 0.1;
    f.settings.up = -2.5;
    f.settings.openingDegrees = 12.345678901234567;
    f.settings.tiltDegrees = -7.0 / 3.0;
  }
  return m;
}

// A model without fins or textures, built by hand (no geom code), with doubles that must survive bit-exactly.
inline FishModel makeHandModel() {
  FishModel m;
  m.photoWidth = 40;
  m.photoHeight = 30;
  m.params.sections = 2;
  m.params.sectionPoints = 4;
  m.params.headRight = false;
  m.params.depthRatio = 0.1;
  m.params.depthScale = std::nextafter(1.0, 2.0);
  for (int i = 0; i < 8; ++i) {
    const double t = 2 * 3.141592653589793 * i / 8;
    m.bodyOutline.control.push_back({20 + 15 * std::cos(t), 15 - 8 * std::sin(t)});
  }
  m.fitMeanError = 1e-310;  // subnormal
  m.fitMaxError = 123456789.123456789;
  m.axis = BodyAxis{{5.0, 15.0}, {35.0, 15.0}, false, -0.0};
  for (int k = 0; k < 2; ++k) {
    BodySection s;
    s.s = (k + 0.5) / 2;
    s.center = {5.0 + 30 * s.s, 15.0};
    s.a = 7.0 + k / 3.0;
    s.b = s.a * 0.1;
    for (int j = 0; j < 4; ++j) {
      const double t = 2 * 3.141592653589793 * j / 4;
      s.shape.control.push_back({s.a * std::cos(t), s.b * std::sin(t)});
    }
    m.sections.push_back(s);
  }
  return m;
}

// A small closed mesh (tetrahedron) in the model's frame, for encodeModelGlb without the mesh builders.
inline MeshData tetrahedron(float x, float y, float r) {
  MeshData m;
  const glm::vec3 p[4] = {{x + r, y + r, r}, {x + r, y - r, -r}, {x - r, y + r, -r}, {x - r, y - r, r}};
  for (const glm::vec3& q : p) {
    m.positions.push_back(q);
    m.normals.push_back(glm::normalize(q - glm::vec3(x, y, 0)));
    m.uvs.push_back({0.5f, 0.5f});
  }
  m.indices = {0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2};
  return m;
}

// ---------------------------------------------------------------------------------------------------------------
// GLB surgery. Only for files this project wrote (a JSON chunk, then a BIN chunk).

struct Glb {
  nlohmann::json doc;
  std::string bin;
};

inline std::uint32_t u32At(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, s.data() + at, 4);  // little-endian host (x86-64, aarch64)
  return v;
}
inline void putU32(std::string& s, std::size_t at, std::uint32_t v) { std::memcpy(s.data() + at, &v, 4); }

inline Glb splitGlb(const std::string& file) {
  if (file.size() < 20 || file.compare(0, 4, "glTF") != 0) throw std::runtime_error("not a GLB");
  const std::uint32_t jsonLen = u32At(file, 12);
  Glb g;
  g.doc = nlohmann::json::parse(file.substr(20, jsonLen));
  const std::size_t binAt = 20 + jsonLen;
  if (file.size() >= binAt + 8) g.bin = file.substr(binAt + 8, u32At(file, binAt));
  return g;
}

inline std::string joinGlbText(std::string jsonText, std::string bin) {
  while (jsonText.size() % 4) jsonText += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string out = "glTF";
  out.resize(12);
  putU32(out, 4, 2);
  std::string chunk(8, '\0');
  putU32(chunk, 0, static_cast<std::uint32_t>(jsonText.size()));
  putU32(chunk, 4, 0x4E4F534A);
  out += chunk + jsonText;
  if (!bin.empty()) {
    putU32(chunk, 0, static_cast<std::uint32_t>(bin.size()));
    putU32(chunk, 4, 0x004E4942);
    out += chunk + bin;
  }
  putU32(out, 8, static_cast<std::uint32_t>(out.size()));
  return out;
}

inline std::string joinGlb(const Glb& g) { return joinGlbText(g.doc.dump(), g.bin); }

// Byte offset in `bin` of element `element` of accessor `index` (tightly packed views, as we write them).
inline std::size_t accessorByte(const Glb& g, int index, std::size_t element, std::size_t elementBytes) {
  const auto& a = g.doc["accessors"][index];
  const auto& v = g.doc["bufferViews"][a["bufferView"].get<int>()];
  return v.value("byteOffset", std::size_t{0}) + a.value("byteOffset", std::size_t{0}) + element * elementBytes;
}

}  // namespace fish::io::test
