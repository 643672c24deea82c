// Morph-target export: read back with tinygltf; one mesh, one target per model, names and weights, deltas that
// rebuild each model's body mesh.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tiny_gltf.h>

#include "../geom/blend_test_util.h"
#include "geom/body_surface.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "io/model_file.h"
#include "io/morph_export.h"
#include "support/test_support.h"

namespace fish::io {
namespace {

using test::SynthFish;

using fish::test::codeOf;

bool keepImage(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int, void*) {
  return true;  // the PNG bytes are not decoded here
}

tinygltf::Model readGlb(const std::vector<std::uint8_t>& bytes) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keepImage, nullptr);
  tinygltf::Model g;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromMemory(&g, &err, &warn, bytes.data(), static_cast<unsigned int>(bytes.size()));
  EXPECT_TRUE(ok) << err;
  return g;
}

std::vector<glm::vec3> readVec3(const tinygltf::Model& g, int accessor) {
  const tinygltf::Accessor& a = g.accessors.at(accessor);
  const tinygltf::BufferView& v = g.bufferViews.at(a.bufferView);
  std::vector<glm::vec3> out(a.count);
  std::memcpy(out.data(), g.buffers.at(v.buffer).data.data() + v.byteOffset + a.byteOffset, a.count * 12);
  return out;
}

struct Models {
  CanonicalModel a, b, c;
  Models()
      : a(toCanonical(test::synthModel({}))),
        b(toCanonical(test::synthModel(SynthFish{.exponent = 4.0, .red = 40}))),
        c(toCanonical(test::synthModel(SynthFish{.egg = 0.6, .pectoral = true, .red = 120}))) {}
};

TEST(MorphExportTest, OneMeshWithATargetPerModel) {
  const Models m;
  const std::vector<const CanonicalModel*> models = {&m.a, &m.b, &m.c};
  const std::vector<std::string> names = {"round", "boxy", "egg"};
  const std::vector<double> w = {1.0, 0.6, 0.4};  // written normalised
  const std::vector<std::uint8_t> bytes = encodeMorphTargetsGlb(models, names, w);
  const tinygltf::Model g = readGlb(bytes);
  ASSERT_EQ(g.meshes.size(), 1u);
  const tinygltf::Mesh& mesh = g.meshes[0];
  ASSERT_EQ(mesh.primitives.size(), 1u);
  const tinygltf::Primitive& prim = mesh.primitives[0];
  ASSERT_EQ(prim.targets.size(), 3u);
  ASSERT_EQ(mesh.weights.size(), 3u);
  EXPECT_NEAR(mesh.weights[0], 0.5, 1e-12);
  EXPECT_NEAR(mesh.weights[1], 0.3, 1e-12);
  EXPECT_NEAR(mesh.weights[2], 0.2, 1e-12);
  ASSERT_TRUE(mesh.extras.Has("targetNames"));
  const tinygltf::Value& tn = mesh.extras.Get("targetNames");
  ASSERT_EQ(tn.ArrayLen(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(tn.Get(i).Get<std::string>(), names[i]);
  // Shared topology: K_c section rings and 2 kBodyCapRings cap rings of S samples + 2 apexes.
  const std::vector<glm::vec3> base = readVec3(g, prim.attributes.at("POSITION"));
  EXPECT_EQ(base.size(), static_cast<std::size_t>((kCanonSections + 2 * kBodyCapRings) * kCanonSectionSamples + 2));
  EXPECT_EQ(g.images.size(), 1u);
  // base + delta_i = model i's own body mesh in the blend's frame.
  const CanonicalModel blended = blend(models, w);
  FromCanonicalOptions opt;
  opt.frame = blended.frame;
  for (int i = 0; i < 3; ++i) {
    const std::vector<glm::vec3> d = readVec3(g, prim.targets[i].at("POSITION"));
    ASSERT_EQ(d.size(), base.size());
    const MeshData own = bodyMesh(fromCanonical(*models[i], opt));
    double worst = 0.0;
    for (std::size_t v = 0; v < d.size(); ++v)
      worst = std::max(worst, static_cast<double>(glm::length(base[v] + d[v] - own.positions[v])));
    EXPECT_LT(worst, 1e-3) << i;
  }
  // Not a fishmodel model file.
  EXPECT_EQ(codeOf([&] { decodeModelGlb(bytes, "morph.glb"); }), ExitCode::DataErr);
}

TEST(MorphExportTest, BadInput) {
  const Models m;
  EXPECT_EQ(codeOf([&] { encodeMorphTargetsGlb({}, {}, {}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { encodeMorphTargetsGlb({&m.a, &m.b}, {"a"}, {0.5, 0.5}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { encodeMorphTargetsGlb({&m.a, &m.b}, {"a", "b"}, {0.5}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { encodeMorphTargetsGlb({&m.a, &m.b}, {"a", "b"}, {-1.0, 0.5}); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { encodeMorphTargetsGlb({&m.a, &m.b}, {"a", "b"}, {0.0, 0.0}); }), ExitCode::DataErr);
  // Nothing written on failure; the write itself is atomic.
  const std::filesystem::path dir = std::filesystem::path(FISH_BINARY_DIR) / "morph_export_test";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir / "bad.glb");
  EXPECT_EQ(codeOf([&] { exportMorphTargets({&m.a}, {"a"}, {std::nan("")}, dir / "bad.glb"); }), ExitCode::DataErr);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.glb"));
  exportMorphTargets({&m.a}, {"a"}, {1.0}, dir / "one.glb");
  EXPECT_TRUE(std::filesystem::exists(dir / "one.glb"));
}

}  // namespace
}  // namespace fish::io
