#include "io/model_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "geom/model_builder.h"
#include "io_test_model.h"
#include "io_test_util.h"
#include "support/test_support.h"
#include "seg/image_io.h"

namespace fish::io {
namespace {

using json = nlohmann::json;
using namespace test;
using fish::test::expectError;

std::string toString(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Built once per test binary: buildModel and the PNG encodes are the slow part.
const FishModel& builtModel() {
  static const FishModel m = makeBuiltModel();
  return m;
}
const std::string& builtGlb() {
  static const std::string s = toString(encodeModelGlb(builtModel(), bodyMesh(builtModel()), finMeshes(builtModel())));
  return s;
}

// Loading `bytes` must fail with DataErr and a one-line message that names the file and contains `needle`.
void expectBroken(const std::string& bytes, const std::string& needle) {
  try {
    decodeModelGlb(bytesOf(bytes), "case.glb");
    ADD_FAILURE() << "loaded without error; expected a message containing '" << needle << "'";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), ExitCode::DataErr) << msg;
    EXPECT_EQ(msg.rfind("case.glb: ", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << "'" << needle << "' not in: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-fish exception: " << e.what();
  }
}

// The built model's file with one change to its JSON.
template <class F>
std::string withJson(F&& edit) {
  Glb g = splitGlb(builtGlb());
  edit(g.doc);
  return joinGlb(g);
}

// The built model's file with one textual replacement in its JSON chunk (for what JSON values cannot hold).
std::string withJsonText(const std::string& from, const std::string& to) {
  Glb g = splitGlb(builtGlb());
  std::string text = g.doc.dump();
  const std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("'" + from + "' not in the JSON");
  text.replace(at, from.size(), to);
  return joinGlbText(text, g.bin);
}

json& fishmodel(json& doc) { return doc["asset"]["extras"]["fishmodel"]; }

// ---------------------------------------------------------------------------------------------------------------
// Round trips

TEST(ModelFile, SaveLoadRoundTripIsEqual) {
  ScratchDir dir;
  const FishModel& m = builtModel();
  ASSERT_EQ(m.fins.size(), 3u);
  saveModel(m, dir / "fish.glb");
  const FishModel back = loadModel(dir / "fish.glb");
  // Field by field first, for a readable failure; then the whole thing.
  EXPECT_EQ(back.photoWidth, m.photoWidth);
  EXPECT_EQ(back.photoHeight, m.photoHeight);
  EXPECT_EQ(back.params, m.params);
  EXPECT_EQ(back.bodyOutline, m.bodyOutline);
  EXPECT_EQ(back.axis, m.axis);
  EXPECT_EQ(back.sections, m.sections);
  EXPECT_TRUE(back.bodyTexture == m.bodyTexture);
  ASSERT_EQ(back.fins.size(), m.fins.size());
  for (std::size_t i = 0; i < m.fins.size(); ++i) {
    SCOPED_TRACE(std::string(partName(m.fins[i].kind)));
    EXPECT_EQ(back.fins[i].outline, m.fins[i].outline);
    EXPECT_EQ(back.fins[i].settings, m.fins[i].settings);
    EXPECT_TRUE(back.fins[i].texture == m.fins[i].texture);
  }
  EXPECT_TRUE(back == m);
}

TEST(ModelFile, SaveLoadSaveIsByteIdentical) {
  ScratchDir dir;
  saveModel(builtModel(), dir / "a.glb");
  saveModel(loadModel(dir / "a.glb"), dir / "b.glb");
  const std::string a = readText(dir / "a.glb"), b = readText(dir / "b.glb");
  EXPECT_EQ(a.size(), b.size());
  EXPECT_TRUE(a == b);
  EXPECT_TRUE(a == builtGlb());  // saveModel computes the same meshes as encodeModelGlb's callers
}

// Fin thickness, the depth profile, the eyes switch and the eye itself: saved only when not the default (older
// files keep their bytes), round-trip exactly; a file without them (from before they existed) loads with the
// defaults. The eye gets a mesh per side ("eye", "eye_twin") with the body's material.
TEST(ModelFile, LookFieldsRoundTripAndDefaultWhenMissing) {
  ScratchDir dir;
  FishModel m = builtModel();
  m.fins[0].settings.thicknessPercent = 2.5;
  m.params.depthProfile = DepthProfile::Natural;
  rebuildSections(m);
  m.eye = EyeModel{{120.25, 37.5}, 4.5};
  saveModel(m, dir / "look.glb");
  const FishModel back = loadModel(dir / "look.glb");
  EXPECT_EQ(back.fins[0].settings.thicknessPercent, 2.5);
  EXPECT_EQ(back.params.depthProfile, DepthProfile::Natural);
  ASSERT_TRUE(back.eye);
  EXPECT_EQ(*back.eye, *m.eye);
  EXPECT_TRUE(back == m);
  saveModel(back, dir / "again.glb");
  EXPECT_TRUE(readText(dir / "look.glb") == readText(dir / "again.glb"));
  const Glb g = splitGlb(readText(dir / "look.glb"));
  int eyeNodes = 0, bodyMesh = -1;
  for (const json& n : g.doc["nodes"])
    if (n.value("name", "") == "body") bodyMesh = n["mesh"];
  for (const json& n : g.doc["nodes"]) {
    const std::string name = n.value("name", "");
    if (name != "eye" && name != "eye_twin") continue;
    ++eyeNodes;
    EXPECT_EQ(g.doc["meshes"][n["mesh"].get<int>()]["primitives"][0]["material"],
              g.doc["meshes"][bodyMesh]["primitives"][0]["material"]);
  }
  EXPECT_EQ(eyeNodes, 2);
  // Eyes off: kept in the file, no eye meshes.
  m.params.eyes = false;
  saveModel(m, dir / "off.glb");
  const FishModel off = loadModel(dir / "off.glb");
  EXPECT_FALSE(off.params.eyes);
  EXPECT_TRUE(off.eye);
  EXPECT_EQ(readText(dir / "off.glb").find("\"eye_twin\""), std::string::npos);
  // The defaults are not written at all.
  const std::string plain = builtGlb();
  for (const char* key : {"thickness_percent", "depth_profile", "\"eyes\"", "\"eye\""})
    EXPECT_EQ(plain.find(key), std::string::npos) << key;
  // Bad values are refused with the field named.
  expectBroken(withJson([](json& d) { fishmodel(d)["fins"][0]["settings"]["thickness_percent"] = 50; }),
               "fins[0].settings.thickness_percent must be in 0.1..10");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["depth_profile"] = "flat"; }),
               "params.depth_profile must be \"paper\" or \"natural\"");
  expectBroken(withJson([](json& d) { fishmodel(d)["eye"] = {{"center", {10, 10}}, {"radius", 0}}; }),
               "eye.radius must be in (0,");
  expectBroken(withJson([](json& d) { fishmodel(d)["eye"] = {{"center", {10, 10}}}; }), "eye.radius");
}

// Per-kind fin spline N is saved only when set (older files keep their bytes) and round-trips exactly.
TEST(ModelFile, FinKindSplinePointsRoundTrip) {
  ScratchDir dir;
  FishModel m = builtModel();
  m.params.finKindSplinePoints[partIndex(Part::Caudal)] = 20;
  m.params.finKindSplinePoints[partIndex(Part::Pectoral)] = 9;
  saveModel(m, dir / "kinds.glb");
  const FishModel back = loadModel(dir / "kinds.glb");
  EXPECT_EQ(back.params.finKindSplinePoints, m.params.finKindSplinePoints);
  EXPECT_TRUE(back == m);
  saveModel(back, dir / "again.glb");
  EXPECT_TRUE(readText(dir / "kinds.glb") == readText(dir / "again.glb"));
  EXPECT_EQ(builtGlb().find("fin_kind_spline_points"), std::string::npos);  // unset: not written
}

TEST(ModelFile, HandModelWithoutFinsOrTexturesRoundTripsBitExactly) {
  const FishModel m = makeHandModel();
  const std::string glb = toString(encodeModelGlb(m, tetrahedron(20, 15, 5), {}));
  const Glb g = splitGlb(glb);
  const json& fm = g.doc["asset"]["extras"]["fishmodel"];
  EXPECT_TRUE(fm["fins"].is_null()) << "tinygltf writes [] as null; the header documents it";
  EXPECT_EQ(fm["body"]["texture"], "none");
  EXPECT_EQ(fm["params"]["head_override"], "left");
  EXPECT_EQ(fm["params"]["tilt_override_degrees"], "auto");
  const FishModel back = decodeModelGlb(bytesOf(glb), "mem");
  EXPECT_TRUE(back == m);
  // Bit-exact, not just ==: the subnormal, the next double after 1 and -0.
  EXPECT_EQ(std::memcmp(&back.fitMeanError, &m.fitMeanError, sizeof(double)), 0);
  EXPECT_EQ(std::memcmp(&back.params.depthScale, &m.params.depthScale, sizeof(double)), 0);
  EXPECT_TRUE(std::signbit(back.axis.tiltDegrees));
  EXPECT_EQ(toString(encodeModelGlb(back, tetrahedron(20, 15, 5), {})), glb);
}

TEST(ModelFile, EmptyFinsArrayLoadsLikeNull) {
  const FishModel m = makeHandModel();
  Glb g = splitGlb(toString(encodeModelGlb(m, tetrahedron(20, 15, 5), {})));
  g.doc["asset"]["extras"]["fishmodel"]["fins"] = json::array();
  EXPECT_TRUE(decodeModelGlb(bytesOf(joinGlb(g)), "mem") == m);
}

TEST(ModelFile, LayoutForViewers) {
  const Glb g = splitGlb(builtGlb());
  const json& doc = g.doc;
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  // The root node, parts below it.
  ASSERT_EQ(doc["scenes"].size(), 1u);
  const json& root = doc["nodes"][doc["scenes"][0]["nodes"][0].get<int>()];
  EXPECT_EQ(root["name"], "fish");
  const double scale = root["scale"][0];
  std::vector<std::string> names;
  for (const json& c : root["children"]) names.push_back(doc["nodes"][c.get<int>()]["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"body", "dorsal", "caudal", "pectoral", "pectoral_twin"}));
  double lo = 1e30, hi = -1e30;
  for (const json& mesh : doc["meshes"]) {
    ASSERT_EQ(mesh["primitives"].size(), 1u);
    const json& prim = mesh["primitives"][0];
    const json& pos = doc["accessors"][prim["attributes"]["POSITION"].get<int>()];
    ASSERT_TRUE(pos.contains("min") && pos.contains("max"));
    lo = std::min(lo, pos["min"][0].get<double>());
    hi = std::max(hi, pos["max"][0].get<double>());
    EXPECT_TRUE(prim["attributes"].contains("NORMAL"));
    EXPECT_TRUE(prim["attributes"].contains("TEXCOORD_0"));
    EXPECT_EQ(doc["accessors"][prim["indices"].get<int>()]["componentType"], 5125);  // UNSIGNED_INT
    const json& mat = doc["materials"][prim["material"].get<int>()];
    EXPECT_TRUE(mat["pbrMetallicRoughness"].contains("baseColorTexture"));
    if (mesh["name"] == "body") {
      EXPECT_FALSE(mat.contains("alphaMode"));  // OPAQUE, the default
      EXPECT_FALSE(mat.value("doubleSided", false));
    } else {
      EXPECT_EQ(mat["alphaMode"], "MASK");
      EXPECT_FALSE(mat.value("doubleSided", false));  // fins are closed solids now
    }
  }
  // The fish's axis (tail to snout of the body) is kDefaultLengthMetres long; the meshes reach further (the caudal
  // fin beyond the tail).
  EXPECT_GE((hi - lo) * scale, kDefaultLengthMetres * 0.999);
  EXPECT_LE((hi - lo) * scale, kDefaultLengthMetres * 1.5);
  EXPECT_EQ(doc["scenes"][0]["name"], "fish scene");  // not the root node's name
  EXPECT_EQ(doc["asset"]["generator"], std::string("fishmodel ") + FISHMODEL_VERSION_FOR_TESTS);
  // Twins share their fin's material.
  EXPECT_EQ(doc["materials"].size(), 4u);
  for (const json& img : doc["images"]) {
    EXPECT_EQ(img["mimeType"], "image/png");
    EXPECT_TRUE(img.contains("bufferView"));
    EXPECT_FALSE(img.contains("uri"));
  }
}

// The viewer convention (issue 10): +Y up, the snout towards +Z, the axis along Z with the photo's tilt undone, the
// axis midpoint at the origin, params.lengthMetres long; the photographed flank is the fish's right side when it
// faces right in the photo (-X: glTF's +X is the model's left), its left side when it faces left; for right- and
// left-facing and
// tilted fish alike, so fish from different photos stand the same way in one scene. The root node's TRS is applied
// to the meshes as a viewer does (T R S p).
TEST(ModelFile, ViewerConvention) {
  for (const bool right : {true, false})
    for (const double tilt : {0.0, 12.0, -20.0}) {
      SCOPED_TRACE(std::string(right ? "right" : "left") + ", tilt " + std::to_string(tilt));
      ModelParams params;
      params.headRight = right;
      params.tiltDegrees = tilt;
      params.lengthMetres = tilt == 0.0 ? kDefaultLengthMetres : 0.75;
      const FishModel m = buildModel(makeFishProject(), params);
      const MeshData body = bodyMesh(m);
      const std::vector<FinMesh> fins = finMeshes(m);
      const json doc = splitGlb(toString(encodeModelGlb(m, body, fins))).doc;
      const json& root = doc["nodes"][doc["scenes"][0]["nodes"][0].get<int>()];
      ASSERT_TRUE(root.contains("rotation") && root.contains("scale") && root.contains("translation"));
      const glm::dquat q(root["rotation"][3].get<double>(), root["rotation"][0].get<double>(),
                         root["rotation"][1].get<double>(), root["rotation"][2].get<double>());
      const double sc = root["scale"][0];
      const glm::dvec3 t(root["translation"][0].get<double>(), root["translation"][1].get<double>(),
                         root["translation"][2].get<double>());
      auto view = [&](glm::vec3 p) { return t + q * (sc * glm::dvec3(p)); };
      const double L = params.lengthMetres;
      // The axis ends: the tail at z = -L/2, the snout at +L/2, both on the z axis.
      const glm::dvec3 tail = t + q * (sc * photoToWorld(m, m.axis.tail)), snout = t + q * (sc * photoToWorld(m, m.axis.snout));
      EXPECT_NEAR(snout.z, 0.5 * L, 1e-9 * L);
      EXPECT_NEAR(tail.z, -0.5 * L, 1e-9 * L);
      EXPECT_NEAR(glm::length(glm::dvec2(snout.x, snout.y)), 0.0, 1e-9 * L);
      EXPECT_NEAR(glm::length(glm::dvec2(tail.x, tail.y)), 0.0, 1e-9 * L);
      // The body mesh: its tail apex (vertex 0) behind, its snout apex (last) ahead; symmetric across x = 0.
      EXPECT_LT(view(body.positions.front()).z, -0.4 * L);
      EXPECT_GT(view(body.positions.back()).z, 0.4 * L);
      double xlo = 1e9, xhi = -1e9;
      for (const glm::vec3& p : body.positions) {
        xlo = std::min(xlo, view(p).x);
        xhi = std::max(xhi, view(p).x);
      }
      EXPECT_NEAR(xhi, -xlo, 1e-6 * L);
      // Up is up: the dorsal fin above the axis; the photographed pectoral fin (not the twin) on the fish's right
      // (-X) when it faces right, on its left (+X) when it faces left.
      for (const FinMesh& f : fins) {
        glm::dvec3 c(0.0);
        for (const glm::vec3& p : f.mesh.positions) c += view(p);
        c /= static_cast<double>(f.mesh.positions.size());
        if (f.kind == Part::Dorsal) EXPECT_GT(c.y, 0.05 * L);
        if (f.kind == Part::Pectoral) EXPECT_LT((f.twin ? -c.x : c.x) * (right ? 1.0 : -1.0), 0.0);
      }
      // The length round-trips (written only when not the default).
      const FishModel back = decodeModelGlb(encodeModelGlb(m, body, fins), "v.glb");
      EXPECT_EQ(back.params.lengthMetres, L);
      EXPECT_EQ(fishmodel(const_cast<json&>(doc))["params"].contains("length_m"), L != kDefaultLengthMetres);
    }
  ModelParams bad;
  bad.lengthMetres = 0.0;
  EXPECT_EQ(fish::test::codeOf([&] { checkParams(bad); }), ExitCode::Usage);
}

TEST(ModelFile, TexturesAreCroppedAndRebuiltExactly) {
  const FishModel& m = builtModel();
  const Glb g = splitGlb(builtGlb());
  const json& fm = g.doc["asset"]["extras"]["fishmodel"];
  std::vector<json> refs = {fm["body"]["texture"]};
  for (const json& f : fm["fins"]) refs.push_back(f["texture"]);
  for (const json& t : refs) {
    SCOPED_TRACE(t.dump());
    const int w = t["size"][0], h = t["size"][1];
    EXPECT_LT(w * h, m.photoWidth * m.photoHeight / 2);  // every part covers far less than the photo
    const json& view = g.doc["bufferViews"][g.doc["images"][t["image"].get<int>()]["bufferView"].get<int>()];
    const std::string png = g.bin.substr(view.value("byteOffset", 0u), view["byteLength"].get<std::size_t>());
    const seg::ImageHeader header = seg::readImageHeader(bytesOf(png), "png");
    EXPECT_EQ(header.width, w);
    EXPECT_EQ(header.height, h);
  }
  const FishModel back = decodeModelGlb(bytesOf(builtGlb()), "mem");
  EXPECT_TRUE(back.bodyTexture == m.bodyTexture);
  for (std::size_t i = 0; i < m.fins.size(); ++i) EXPECT_TRUE(back.fins[i].texture == m.fins[i].texture);
}

// ---------------------------------------------------------------------------------------------------------------
// The writer refuses what the loader would refuse (a bug in the caller: Software), before writing anything.

void expectCannotSave(const FishModel& m, const MeshData& body, const std::vector<FinMesh>& fins,
                      const std::string& needle) {
  try {
    encodeModelGlb(m, body, fins);
    ADD_FAILURE() << "saved; expected a message containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Software) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("cannot save model: ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << "'" << needle << "' not in: " << e.what();
  }
}

TEST(ModelFile, WriterRefusesModelsThatWouldNotLoad) {
  const MeshData body = tetrahedron(20, 15, 5);
  FishModel m = makeHandModel();
  m.sections[1].a = std::numeric_limits<double>::quiet_NaN();
  expectCannotSave(m, body, {}, "asset.extras.fishmodel.body.sections[1].a must be a finite number, got NaN");
  m = makeHandModel();
  m.params.sections = 3;  // but two sections
  expectCannotSave(m, body, {}, "has 2 sections, but params.sections is 3");
  m = makeHandModel();
  m.params.sectionPoints = 0;
  expectCannotSave(m, body, {}, "params are out of range");
  m = makeHandModel();
  m.bodyTexture = Image(m.photoWidth, m.photoHeight, 3);
  expectCannotSave(m, body, {}, "3 channels");
  m = makeHandModel();
  m.bodyTexture = Image(m.photoWidth + 1, m.photoHeight, 4);
  expectCannotSave(m, body, {}, "texture is 41x30");
  m = makeHandModel();
  MeshData bad = body;
  bad.positions[2].y = std::numeric_limits<float>::infinity();
  expectCannotSave(m, bad, {}, "non-finite position");
  bad = body;
  bad.indices[4] = 9;
  expectCannotSave(m, bad, {}, "index past its vertices");
  FinMesh orphan;
  orphan.kind = Part::Dorsal;
  orphan.fin = 0;
  orphan.mesh = body;
  expectCannotSave(m, body, {orphan}, "refers to fin 0, the model has 0");
}

// ---------------------------------------------------------------------------------------------------------------
// Broken containers

TEST(ModelFileBroken, EmptyAndTruncatedHeaders) {
  expectBroken("", "the file is empty");
  expectBroken("glTF", "truncated: 4 bytes, shorter than the 12-byte GLB header");
  expectBroken(builtGlb().substr(0, 12), "truncated: the GLB header says");
  std::string headerOnly = builtGlb().substr(0, 12);
  putU32(headerOnly, 8, 12);
  expectBroken(headerOnly, "truncated: no JSON chunk");
  std::string shortChunk = builtGlb().substr(0, 16);
  putU32(shortChunk, 8, 16);
  expectBroken(shortChunk, "JSON chunk header at byte 12 needs 8 bytes, 4 are left");
}

TEST(ModelFileBroken, EveryTruncationIsADataErr) {
  const std::string& full = builtGlb();
  // Cut everywhere in the headers and the JSON, then every ~1 % through the BIN chunk.
  const std::size_t jsonEnd = 20 + u32At(full, 12);
  for (std::size_t cut = 0; cut < full.size(); cut += cut < jsonEnd + 16 ? 1 + cut / 64 : full.size() / 97 + 1) {
    SCOPED_TRACE(cut);
    expectBroken(full.substr(0, cut), cut == 0 ? "empty" : "truncated");
  }
}

TEST(ModelFileBroken, BadMagic) {
  std::string s = builtGlb();
  s[3] = 'X';
  expectBroken(s, "not a glTF binary (.glb) file: the magic is \"glTX\"");
}

TEST(ModelFileBroken, BadGlbVersion) {
  std::string s = builtGlb();
  putU32(s, 4, 1);
  expectBroken(s, "GLB version 1 is not supported (expected 2");
}

TEST(ModelFileBroken, LengthDoesNotMatchFile) {
  expectBroken(builtGlb() + "xxxx", "(data after the end)");
  std::string s = builtGlb();
  putU32(s, 8, static_cast<std::uint32_t>(s.size() + 4));
  expectBroken(s, "truncated: the GLB header says");
}

TEST(ModelFileBroken, JsonChunkLengthPastTheEnd) {
  std::string s = builtGlb();
  putU32(s, 12, static_cast<std::uint32_t>(s.size()));
  expectBroken(s, "JSON chunk length " + std::to_string(s.size()) + " runs past the end of the file");
}

TEST(ModelFileBroken, BinChunkLengthPastTheEnd) {
  std::string s = builtGlb();
  const std::size_t binAt = 20 + u32At(s, 12);
  // 8 bytes too long: tinygltf 2.7.0 alone accepts this (it forgets the chunk header) and reads past the buffer.
  putU32(s, binAt, u32At(s, binAt) + 8);
  expectBroken(s, "BIN chunk length");
  expectBroken(s, "runs past the end of the file");
  putU32(s, binAt, 0xfffffff0u);
  expectBroken(s, "BIN chunk length 4294967280 runs past the end of the file");
}

TEST(ModelFileBroken, ChunkTypesAndAlignment) {
  std::string s = builtGlb();
  putU32(s, 16, 0x12345678);
  expectBroken(s, "the first chunk is not JSON (its type is 0x12345678)");
  s = builtGlb();
  const std::size_t binAt = 20 + u32At(s, 12);
  putU32(s, binAt + 4, 0x41414141);
  expectBroken(s, "the second chunk is not BIN");
  s = builtGlb() + std::string(8, '\0');
  putU32(s, 8, static_cast<std::uint32_t>(s.size()));
  putU32(s, s.size() - 8, 0);
  putU32(s, s.size() - 4, 0x004E4942);
  expectBroken(s, "unexpected chunk 2");
  const Glb g = splitGlb(builtGlb());
  std::string text = g.doc.dump();
  while (text.size() % 4 != 1) text += ' ';
  std::string odd = joinGlbText("", g.bin);  // well-formed shell, then an unpadded JSON chunk spliced in
  odd = odd.substr(0, 12) + std::string(8, '\0') + text + odd.substr(20);
  putU32(odd, 12, static_cast<std::uint32_t>(text.size()));
  putU32(odd, 16, 0x4E4F534A);
  putU32(odd, 8, static_cast<std::uint32_t>(odd.size()));
  expectBroken(odd, "JSON chunk length " + std::to_string(text.size()) + " is not a multiple of 4");
}

TEST(ModelFileBroken, JsonSyntaxAndSize) {
  const Glb g = splitGlb(builtGlb());
  expectBroken(joinGlbText("{\"asset\": ", g.bin), "the JSON chunk is not valid JSON");
  expectBroken(joinGlbText("[1, 2]", g.bin), "the JSON chunk is not a JSON object");
  // Deep nesting would overflow tinygltf's recursive copy of "extras": refused by our parser first.
  std::string deep = std::string(200, '[') + std::string(200, ']');
  expectBroken(withJsonText("\"generator\":", "\"deep\":" + deep + ",\"generator\":"), "nested deeper than 64 levels");
  expectBroken(withJson([](json& d) {
                 d["nodes"] = json::array();
                 for (int i = 0; i < 5000; ++i) d["nodes"].push_back(json::object());
               }),
               "nodes has 5000 entries, more than the limit of 4096");
  expectBroken(withJson([](json& d) { d["meshes"] = json::object(); }), "meshes must be an array");
}

// ---------------------------------------------------------------------------------------------------------------
// Dangling indices and ranges

TEST(ModelFileBroken, DanglingIndices) {
  expectBroken(withJson([](json& d) { d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 999; }),
               "meshes[0].primitives[0].attributes.POSITION refers to accessors[999], the file has");
  // tinygltf 2.7.0 checks this one itself while loading (its message).
  expectBroken(withJson([](json& d) { d["meshes"][1]["primitives"][0]["indices"] = 999; }),
               "not a valid glTF file: primitive indices accessor out of bounds");
  expectBroken(withJson([](json& d) { d["accessors"][2]["bufferView"] = 999; }),
               "accessors[2].bufferView refers to bufferViews[999]");
  expectBroken(withJson([](json& d) { d["bufferViews"][0]["buffer"] = 3; }),
               "bufferViews[0].buffer refers to buffers[3], the file has 1");
  expectBroken(withJson([](json& d) { d["images"][0]["bufferView"] = 999; }),
               "images[0].bufferView refers to bufferViews[999]");
  expectBroken(withJson([](json& d) { d["meshes"][0]["primitives"][0]["material"] = 42; }),
               "meshes[0].primitives[0].material refers to materials[42]");
  expectBroken(withJson([](json& d) { d["textures"][0]["source"] = 42; }), "textures[0].source refers to images[42]");
  expectBroken(withJson([](json& d) { d["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"] = 42; }),
               "materials[0].pbrMetallicRoughness.baseColorTexture.index refers to textures[42]");
  expectBroken(withJson([](json& d) { d["nodes"][0]["mesh"] = 42; }), "nodes[0].mesh refers to meshes[42]");
  expectBroken(withJson([](json& d) { d["scenes"][0]["nodes"][0] = 42; }), "scenes[0].nodes[0] refers to nodes[42]");
  expectBroken(withJson([](json& d) {
                 const int n = static_cast<int>(d["nodes"].size());
                 d["nodes"].push_back({{"children", {n + 1}}});
                 d["nodes"].push_back({{"children", {n}}});
               }),
               " is its own ancestor (the node hierarchy has a cycle)");
  expectBroken(withJson([](json& d) { d["nodes"][1]["children"] = {0}; }), "which already has a parent");
  expectBroken(withJson([](json& d) { d["bufferViews"][0]["buffer"] = -1; }),
               "bufferViews[0].buffer must be an integer >= 0");
}

TEST(ModelFileBroken, RangesPastTheirContainers) {
  expectBroken(withJson([](json& d) { d["bufferViews"][0]["byteLength"] = 1u << 30; }),
               "bufferViews[0] bytes 0..1073741824 run past the end of buffers[0]");
  // The image's own bufferView: tinygltf 2.7.0 would hand those bytes to the image loader unchecked.
  expectBroken(withJson([](json& d) {
                 const int v = d["images"][0]["bufferView"];
                 d["bufferViews"][v]["byteOffset"] = d["buffers"][0]["byteLength"];
               }),
               "run past the end of buffers[0]");
  expectBroken(withJson([](json& d) { d["buffers"][0]["byteLength"] = 1u << 30; }),
               "buffers[0].byteLength 1073741824 is larger than the BIN chunk");
  expectBroken(withJson([](json& d) { d["accessors"][0]["count"] = d["accessors"][0]["count"].get<int>() + 1; }),
               "runs past the end of bufferViews[");
  expectBroken(withJson([](json& d) { d["accessors"][0]["byteOffset"] = 2; }),
               "is not aligned to its 4-byte components");
  expectBroken(withJson([](json& d) { d["accessors"][0]["componentType"] = 5124; }),
               "accessors[0].componentType is not a glTF component type: 5124");
}

TEST(ModelFileBroken, IndexPastTheVertices) {
  Glb g = splitGlb(builtGlb());
  const int indices = g.doc["meshes"][0]["primitives"][0]["indices"];
  const std::uint32_t bad = 1'000'000;
  std::memcpy(g.bin.data() + accessorByte(g, indices, 5, 4), &bad, 4);
  expectBroken(joinGlb(g), "(indices of meshes[0].primitives[0]) index 1000000 at element 5 is past the");
}

TEST(ModelFileBroken, NonFinitePositionsAndNormals) {
  for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(),
                    -std::numeric_limits<float>::infinity()}) {
    SCOPED_TRACE(bad);
    for (const char* attr : {"POSITION", "NORMAL", "TEXCOORD_0"}) {
      Glb g = splitGlb(builtGlb());
      const int acc = g.doc["meshes"][2]["primitives"][0]["attributes"][attr];
      const std::size_t elementBytes = std::string(attr) == "TEXCOORD_0" ? 8 : 12;
      std::memcpy(g.bin.data() + accessorByte(g, acc, 3, elementBytes) + 4, &bad, 4);  // component 1 of element 3
      expectBroken(joinGlb(g), std::string("(") + attr + " of meshes[2].primitives[0]) has " +
                                   (std::isnan(bad) ? "NaN" : "an infinite value") + " at element 3");
    }
  }
}

TEST(ModelFileBroken, MorphTargetCounts) {
  // One target (the primitive's own POSITION as its displacement), with two weights, then two target names.
  auto target = [](json& d) {
    json& p = d["meshes"][0]["primitives"][0];
    p["targets"] = json::array({{{"POSITION", p["attributes"]["POSITION"]}}});
  };
  expectBroken(withJson([&](json& d) {
                 target(d);
                 d["meshes"][0]["weights"] = {0.5, 0.5};
               }),
               "meshes[0].weights has 2 values for 1 morph targets");
  expectBroken(withJson([&](json& d) {
                 target(d);
                 d["meshes"][0]["extras"] = {{"targetNames", {"a", "b"}}};
               }),
               "meshes[0].extras.targetNames must be an array of 1 names");
  expectBroken(withJson([&](json& d) {
                 target(d);
                 d["nodes"][0]["weights"] = {0.5, 0.5, 0.5};
               }),
               "nodes[0].weights has 3 values for 1 morph targets");
  expectBroken(withJson([&](json& d) {
                 target(d);
                 d["meshes"][0]["primitives"][0]["targets"][0]["POSITION"] = 77;
               }),
               "targets[0].POSITION refers to accessors[77]");
}

// ---------------------------------------------------------------------------------------------------------------
// URIs: a model file never refers to another file.

TEST(ModelFileBroken, ExternalUrisAreRefused) {
  ScratchDir dir;
  std::filesystem::create_directory(dir / "sub");
  writeText(dir / "fish.bin", std::string(64, 'x'));
  for (const std::string uri : {"fish.bin", "../fish.bin", "../../../../etc/passwd", "/etc/passwd", ".", "sub",
                                "sub/", "file:///etc/passwd", "%2e%2e/fish.bin"}) {
    SCOPED_TRACE(uri);
    const std::string buffer = withJson([&](json& d) { d["buffers"][0]["uri"] = uri; });
    expectBroken(buffer, "buffers[0].uri is " + json(uri).dump() + ": external URIs are not allowed");
    const std::string image = withJson([&](json& d) {
      d["images"][0].erase("bufferView");
      d["images"][0]["uri"] = uri;
    });
    expectBroken(image, "images[0].uri is " + json(uri).dump() + ": external URIs are not allowed");
    // From a real file in a folder where those paths exist, through the public entry point.
    writeText(dir / "case.glb", buffer);
    try {
      loadModel(dir / "case.glb");
      ADD_FAILURE() << "loaded";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataErr);
      EXPECT_NE(std::string(e.what()).find("external URIs are not allowed"), std::string::npos) << e.what();
    }
  }
  expectBroken(withJson([](json& d) { d["buffers"][0]["uri"] = 5; }), "buffers[0].uri must be a string");
}

// ---------------------------------------------------------------------------------------------------------------
// Our extras

TEST(ModelFileBroken, NonFiniteNumbersInExtras) {
  for (const std::string bad : {"NaN", "nan", "Infinity", "-Infinity", "1e999", "-1e400"}) {
    SCOPED_TRACE(bad);
    expectBroken(withJsonText("\"depth_ratio\":0.5", "\"depth_ratio\":" + bad),
                 "the JSON chunk is not valid JSON at asset.extras.fishmodel.params.depth_ratio");
    expectBroken(withJsonText("\"sections\":[{\"a\":", "\"sections\":[{\"a\":" + bad),
                 "not valid JSON at asset.extras.fishmodel.body.sections[0].a");
  }
}

TEST(ModelFileBroken, MissingExtrasFields) {
  for (const std::string ptr :
       {"/version", "/photo", "/photo/width", "/params", "/params/sections", "/params/depth_ratio",
        "/params/head_override", "/params/tilt_override_degrees", "/body", "/body/outline", "/body/fit_error",
        "/body/axis", "/body/axis/tail", "/body/axis/head_right", "/body/sections", "/body/sections/3/shape",
        "/body/sections/0/s", "/body/texture", "/fins", "/fins/0/kind", "/fins/1/settings/along", "/fins/2/base",
        "/fins/2/depth", "/fins/0/paired", "/fins/0/texture", "/fins/1/texture/offset"}) {
    SCOPED_TRACE(ptr);
    const json::json_pointer p(ptr);
    std::string where = "asset.extras.fishmodel" + ptr;
    for (std::size_t i = 0; i < where.size(); ++i) {
      if (where[i] != '/') continue;
      std::size_t end = where.find('/', i + 1);
      const std::string piece = where.substr(i + 1, end == std::string::npos ? std::string::npos : end - i - 1);
      if (!piece.empty() && std::isdigit(static_cast<unsigned char>(piece[0])))
        where.replace(i, piece.size() + 1, "[" + piece + "]");
      else
        where[i] = '.';
    }
    expectBroken(withJson([&](json& d) { fishmodel(d)[p.parent_pointer()].erase(p.back()); }), where + " is missing");
  }
  // Without the scene's copy too (only one of the two is enough: see SceneExtrasAsBlenderKeepsThem).
  expectBroken(withJson([](json& d) {
                 d["asset"]["extras"].erase("fishmodel");
                 d["scenes"][0].erase("extras");
               }),
               "not a fishmodel file: asset.extras.fishmodel is missing (and no scene holds it: re-exported from "
               "Blender, tick Include > Custom Properties)");
  expectBroken(withJson([](json& d) {
                 d["asset"].erase("extras");
                 d["scenes"][0]["extras"].erase("fishmodel");
               }),
               "not a fishmodel file");
  // A broken field of the scene's copy is reported where it is.
  expectBroken(withJson([](json& d) {
                 d["asset"].erase("extras");
                 d["scenes"][0]["extras"]["fishmodel"]["body"].erase("axis");
               }),
               "scenes[0].extras.fishmodel.body.axis is missing");
}

// The parameters are also in the scene's extras, where Blender's importer and exporter keep them (as the scene's
// custom properties): a file whose asset.extras are gone loads from that copy, equal to the original. Another
// program's file (its generator not fishmodel) finds its textures by image name when the images were reordered,
// and is refused when a part's mesh is not the one the parameters make (moved, missing); the Blender round trip
// itself is tests/blender/blender_check.py.
TEST(ModelFile, SceneExtrasAsBlenderKeepsThem) {
  const FishModel& m = builtModel();
  const Glb g = splitGlb(builtGlb());
  EXPECT_EQ(g.doc["scenes"][0]["extras"]["fishmodel"], g.doc["asset"]["extras"]["fishmodel"]);
  EXPECT_EQ(decodeModelGlb(bytesOf(withJson([](json& d) { d["asset"].erase("extras"); })), "s.glb"), m);

  // As Blender writes it: another generator, the asset's extras gone, the images in another order (their
  // references in the extras left pointing at the old indices), every mesh as it was.
  auto foreign = [](json& d) {
    d["asset"].erase("extras");
    d["asset"]["generator"] = "Khronos glTF Blender I/O v4.2.57";
    json& imgs = d["images"];
    ASSERT_GE(imgs.size(), 2u);
    std::swap(imgs[0], imgs[1]);
    for (json& tex : d["textures"]) {
      if (tex["source"] == 0) tex["source"] = 1;
      else if (tex["source"] == 1) tex["source"] = 0;
    }
  };
  EXPECT_EQ(decodeModelGlb(bytesOf(withJson(foreign)), "b.glb"), m);
  // Ours stay strict: a reference to the wrong image is an error, not looked up by name.
  expectBroken(withJson([](json& d) {
                 json& imgs = d["images"];
                 std::swap(imgs[0], imgs[1]);
               }),
               "images[");

  // A part renamed (so missing), and a moved mesh: refused, naming the part.
  expectBroken(withJson([&](json& d) {
                 foreign(d);
                 for (json& n : d["nodes"])
                   if (n.value("name", "") == "dorsal") n["name"] = "Dorsal fin";
               }),
               "the dorsal mesh is missing");
  expectBroken(withJson([&](json& d) {
                 foreign(d);
                 for (json& n : d["nodes"])
                   if (n.value("name", "") == "body") n["translation"] = {0.0, 5.0, 0.0};  // 5 photo px up
               }),
               "the body mesh was edited in another program");
}

TEST(ModelFileBroken, WrongTypesAndCounts) {
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["sections"] = "40"; }),
               "asset.extras.fishmodel.params.sections must be an integer");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["depth_ratio"] = "0.5"; }),
               "params.depth_ratio must be a number, got the string \"0.5\"");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["sections"].erase(0); }),
               "body.sections has 39 sections, but params.sections is 40");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["sections"][7]["shape"].erase(0); }),
               "body.sections[7].shape has 7 control points, expected 8");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["outline"] = {{1, 2}, {3, 4}}; }),
               "body.outline has 2 control points, expected 3..4096");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["sections"][3]["s"] = 0.0; }),
               "body.sections[3].s must be in (0, 1) and larger than the previous section's, got 0.0");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["sections"][3]["a"] = -1.0; }),
               "body.sections[3].a must be >= 0, got -1.0");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["axis"]["tail"] = {1.0}; }),
               "body.axis.tail must be a point [x, y]");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["outline"][0][1] = 1e300; }),
               "body.outline[0][1] must be within +-1e9 pixels");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["head_override"] = true; }),
               "params.head_override must be \"auto\", \"right\" or \"left\", got true");
  expectBroken(withJson([](json& d) { fishmodel(d)["fins"][1]["kind"] = "body"; }), "fins[1].kind must be a fin kind");
  expectBroken(withJson([](json& d) { fishmodel(d)["fins"][1]["kind"] = fishmodel(d)["fins"][0]["kind"]; }),
               "fins[1].kind repeats \"dorsal\"");
  expectBroken(withJson([](json& d) { fishmodel(d)["fins"][0]["paired"] = 1; }),
               "fins[0].paired must be true or false");
  expectBroken(withJson([](json& d) { fishmodel(d)["photo"]["width"] = 0; }), "photo.width must be an integer in 1..");
  expectBroken(withJson([](json& d) { fishmodel(d)["surprise"] = 1; }), "has unknown field \"surprise\"");
}

TEST(ModelFileBroken, ParamsOutOfRangeAndVersion) {
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["section_points"] = 1000; }),
               "asset.extras.fishmodel.params are out of range: ");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["tilt_override_degrees"] = 90.0; }),
               "params are out of range: ");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["fin_kind_spline_points"] = {{"caudal", 3}}; }),
               "params are out of range: model parameter out of range: caudal spline points must be 0 or 6..128");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["fin_kind_spline_points"] = {{"body", 12}}; }),
               "fin_kind_spline_points names no fin kind");
  expectBroken(withJson([](json& d) { fishmodel(d)["params"]["fin_kind_spline_points"] = {{"dorsal", "many"}}; }),
               "fin_kind_spline_points.dorsal");
  expectBroken(withJson([](json& d) { fishmodel(d)["version"] = 2; }),
               "case.glb: model file version 2 is not supported (this build reads version 1)");
  expectBroken(withJson([](json& d) { fishmodel(d)["version"] = "1"; }), "version must be an integer");
}

TEST(ModelFileBroken, TextureReferences) {
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["texture"]["image"] = 99; }),
               "body.texture.image refers to images[99]");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["texture"]["offset"] = {159, 0}; }),
               "body.texture.size[0] must be an integer in 1..1");
  expectBroken(withJson([](json& d) { fishmodel(d)["body"]["texture"]["size"][1] = 3; }),
               "but asset.extras.fishmodel.body.texture.size is");
  expectBroken(withJson([](json& d) { d["images"][0]["mimeType"] = "image/jpeg"; }),
               "images[0] must be a PNG (mimeType \"image/png\"), got \"image/jpeg\"");
  // Corrupt PNG bytes (the header survives, the data does not).
  Glb g = splitGlb(builtGlb());
  const json& view = g.doc["bufferViews"][g.doc["images"][0]["bufferView"].get<int>()];
  const std::size_t at = view.value("byteOffset", std::size_t{0});
  for (std::size_t i = 40; i < view["byteLength"].get<std::size_t>() - 12; ++i) g.bin[at + i] = '\x55';
  expectBroken(joinGlb(g), "images[0]");
}

// ---------------------------------------------------------------------------------------------------------------
// Files

TEST(ModelFileBroken, MissingFolderAndOversizedFiles) {
  ScratchDir dir;
  try {
    loadModel(dir / "nope.glb");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::NoInput) << e.what();
  }
  try {
    loadModel(dir.path());
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::NoInput) << e.what();
  }
  // Sparse: 256 MiB + 1 without writing it. Refused from its size, before reading.
  const std::filesystem::path big = dir / "big.glb";
  writeText(big, builtGlb());
  ASSERT_EQ(::truncate(big.c_str(), static_cast<off_t>(kMaxModelFileBytes + 1)), 0);
  try {
    loadModel(big);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
    EXPECT_NE(std::string(e.what()).find("larger than the limit"), std::string::npos) << e.what();
  }
}

TEST(ModelFileBroken, RandomCorruptionNeverCrashes) {
  const std::string& full = builtGlb();
  const std::size_t jsonEnd = 20 + u32At(full, 12);
  std::mt19937 rng(12345);
  int loaded = 0;
  for (int iter = 0; iter < 300; ++iter) {
    std::string s = full;
    const int flips = 1 + static_cast<int>(rng() % 4);
    for (int f = 0; f < flips; ++f) {
      // Mostly the JSON chunk (where the structure is), sometimes anywhere.
      const std::size_t at = rng() % 4 ? rng() % jsonEnd : rng() % s.size();
      s[at] = static_cast<char>(rng() & 255);
    }
    try {
      decodeModelGlb(bytesOf(s), "fuzz.glb");
      ++loaded;  // a flip in pixel data or in padding can leave a valid file
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "iteration " << iter << ": non-fish exception: " << e.what();
    }
  }
  EXPECT_LT(loaded, 300);
}

// ---------------------------------------------------------------------------------------------------------------
// Failed saves leave the previous file intact and loadable.

TEST(ModelFileSave, ParentIsARegularFile) {
  ScratchDir dir;
  writeText(dir / "plain", "not a folder");
  try {
    saveModel(builtModel(), dir / "plain" / "fish.glb");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::CantCreate) << e.what();
  }
  EXPECT_EQ(readText(dir / "plain"), "not a folder");
  EXPECT_EQ(listDir(dir.path()), (std::set<std::string>{"plain"}));
}

TEST(ModelFileSave, FileSizeLimitKeepsThePreviousFile) {
  ScratchDir dir;
  const std::filesystem::path path = dir / "fish.glb";
  const FishModel old = makeHandModel();
  const MeshData body = tetrahedron(20, 15, 5);
  saveModel(old, body, {}, path);
  const std::string before = readText(path);
  const std::size_t newSize = builtGlb().size();
  // The new file is cut off at 100 places over its whole length: the write fails (EFBIG), the old one stays.
  for (int i = 0; i < 100; ++i) {
    const rlim_t limit = static_cast<rlim_t>(newSize * i / 100);
    SCOPED_TRACE(limit);
    const int rc = runWithFileSizeLimit(limit, [&] {
      try {
        saveModel(builtModel(), path);
        return 0;
      } catch (const Error& e) {
        return e.code() == ExitCode::IoErr ? 1 : 2;
      }
    });
    EXPECT_EQ(rc, 1);
    ASSERT_EQ(readText(path), before);
  }
  EXPECT_TRUE(loadModel(path) == old);
  EXPECT_EQ(listDir(dir.path()), (std::set<std::string>{"fish.glb"}));  // no temporary files left
  // Without a limit the new one replaces it.
  saveModel(builtModel(), path);
  EXPECT_TRUE(loadModel(path) == builtModel());
}

TEST(ModelFileSave, RefusedModelKeepsThePreviousFile) {
  ScratchDir dir;
  const std::filesystem::path path = dir / "fish.glb";
  saveModel(builtModel(), path);
  FishModel bad = builtModel();
  bad.fins[0].settings.up = std::numeric_limits<double>::infinity();
  try {
    saveModel(bad, path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Software) << e.what();
  }
  EXPECT_EQ(readText(path), builtGlb());
}

// ---------------------------------------------------------------------------------------------------------------
// Limits (issue 8): the GL side limit, the texture memory budget, and files judged by their first bytes.

int textureCount(const FishModel& m) {
  int n = m.bodyTexture.empty() ? 0 : 1;
  for (const FinModel& f : m.fins) n += f.texture.empty() ? 0 : 1;
  return n;
}

TEST(ModelFileLimits, PhotoSidesOverTheGlLimitAreRefused) {
  expectBroken(withJson([](json& d) { fishmodel(d)["photo"]["width"] = 16385; }),
               "asset.extras.fishmodel.photo.width must be an integer in 1..16384, got 16385");
  expectBroken(withJson([](json& d) { fishmodel(d)["photo"]["height"] = 50000; }),
               "asset.extras.fishmodel.photo.height must be an integer in 1..16384, got 50000");
}

TEST(ModelFileLimits, TextureBudgetIsCheckedOnTheDeclaredSizeBeforeDecoding) {
  const int n = textureCount(builtModel());
  ASSERT_GE(n, 3);
  // n photo-size RGBA textures: the largest square photo within 384 MiB, and the next size up.
  int side = 1;
  while (std::uint64_t(side + 1) * std::uint64_t(side + 1) * 4 * std::uint64_t(n) <= kMaxModelTextureBytes) ++side;
  const std::uint64_t over = std::uint64_t(side + 1) * std::uint64_t(side + 1) * 4 * std::uint64_t(n);
  expectBroken(withJson([&](json& d) { fishmodel(d)["photo"] = {{"width", side + 1}, {"height", side + 1}}; }),
               std::to_string(n) + " textures of " + std::to_string(side + 1) + "x" + std::to_string(side + 1) +
                   " take " + std::to_string((over + (1 << 20) - 1) >> 20) +
                   " MiB decoded (photo-size RGBA each), more than the limit of 384 MiB per model");
  // Textures set to "none" do not count: n - 1 of them, at the first size they do not fit.
  int side2 = side;
  while (std::uint64_t(side2) * std::uint64_t(side2) * 4 * std::uint64_t(n - 1) <= kMaxModelTextureBytes) ++side2;
  expectBroken(withJson([&](json& d) {
                 fishmodel(d)["photo"] = {{"width", side2}, {"height", side2}};
                 fishmodel(d)["body"]["texture"] = "none";
               }),
               std::to_string(n - 1) + " textures of " + std::to_string(side2) + "x" + std::to_string(side2));
  checkModelTextureBudget(side, side, static_cast<std::size_t>(n), "m");
  expectError([&] { checkModelTextureBudget(side + 1, side + 1, static_cast<std::size_t>(n), "m"); },
              ExitCode::DataErr, "m: " + std::to_string(n) + " textures of");
  checkModelTextureBudget(7071, 7071, 2, "two 50-megapixel textures fit");
  expectError([] { checkModelTextureBudget(7071, 7071, 3, "m"); }, ExitCode::DataErr, "3 textures of 7071x7071 take 573 MiB");
}

TEST(ModelFileLimits, WriterRefusesTexturesOverTheBudget) {
  // Two 9000 x 8000 textures (550 MiB): the budget is checked first, so their pixel buffers need not be real.
  FishModel m = builtModel();
  m.photoWidth = 9000;
  m.photoHeight = 8000;
  auto claimed = [] {
    Image t;
    t.width = 9000;
    t.height = 8000;
    t.channels = 4;
    t.pixels = {0};
    return t;
  };
  m.bodyTexture = claimed();
  for (FinModel& f : m.fins) f.texture = Image();
  m.fins[0].texture = claimed();
  try {
    encodeModelGlb(m, bodyMesh(builtModel()), {});
    ADD_FAILURE() << "saved";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
    EXPECT_NE(std::string(e.what()).find("cannot save model: 2 textures of 9000x8000 take 550 MiB"), std::string::npos)
        << e.what();
  }
}

TEST(ModelFileLimits, LargeFilesAreJudgedByTheirGlbHeader) {
  ScratchDir dir;
  auto sparse = [&](const std::string& name, const std::string& head, std::uintmax_t size) {
    std::ofstream(dir / name, std::ios::binary) << head;
    std::filesystem::resize_file(dir / name, size);
    return dir / name;
  };
  expectError([&] { loadModel(sparse("junk.glb", "JUNKJUNKJUNKJUNK", 100 << 20)); }, ExitCode::DataErr,
              "not a glTF binary (.glb) file: the magic is \"JUNK\"");
  expectError([&] { loadModel(sparse("v1.glb", std::string("glTF\x01\0\0\0\x0c\0\0\0", 12), 100 << 20)); },
              ExitCode::DataErr, "GLB version 1 is not supported");
  expectError([&] { loadModel(sparse("len.glb", std::string("glTF\x02\0\0\0\x0c\0\0\0", 12), 100 << 20)); },
              ExitCode::DataErr, "the GLB header says 12 bytes, but the file has 104857600 (data after the end)");
  expectError([&] { loadModel(sparse("short.glb", "glTF\x02", 5)); }, ExitCode::DataErr,
              "truncated: 5 bytes, shorter than the 12-byte GLB header");
  // A whole, valid file still loads through the same path.
  std::ofstream(dir / "ok.glb", std::ios::binary) << builtGlb();
  EXPECT_TRUE(loadModel(dir / "ok.glb") == builtModel());
}

}  // namespace
}  // namespace fish::io
