// Morph-target export of a blend (see morph_export.h). tinygltf stays inside this file.
#include "morph_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <tiny_gltf.h>

#include "geom/error.h"
#include "io/gltf_builder.h"
#include "geom/model_builder.h"
#include "io/atomic_file.h"
#include "seg/image_io.h"

namespace fish::io {

namespace {

using Bytes = std::vector<std::uint8_t>;

static_assert(sizeof(glm::vec3) == 12 && sizeof(glm::vec2) == 8, "mesh arrays are written as packed floats");

struct Builder {
  tinygltf::Model g;
  Builder() { g.buffers.emplace_back(); }

  int view(const void* data, std::size_t bytes, int target) {
    return detail::addBufferView(g, data, bytes, target);
  }
  int accessor(int v, int componentType, int type, std::size_t count, std::vector<double> mn = {},
               std::vector<double> mx = {}) {
    return detail::addAccessor(g, v, componentType, type, count, std::move(mn), std::move(mx));
  }
  int vec3(const std::vector<glm::vec3>& p, bool minMax) {
    std::vector<double> lo, hi;
    if (minMax) {
      lo.assign(3, std::numeric_limits<double>::infinity());
      hi.assign(3, -std::numeric_limits<double>::infinity());
      for (const glm::vec3& q : p)
        for (int c = 0; c < 3; ++c) {
          lo[c] = std::min(lo[c], static_cast<double>(q[c]));
          hi[c] = std::max(hi[c], static_cast<double>(q[c]));
        }
    }
    return accessor(view(p.data(), p.size() * sizeof(glm::vec3), TINYGLTF_TARGET_ARRAY_BUFFER),
                    TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, p.size(), lo, hi);
  }
};

}  // namespace

std::vector<std::uint8_t> encodeMorphTargetsGlb(const std::vector<const CanonicalModel*>& models,
                                                const std::vector<std::string>& names,
                                                const std::vector<double>& weights) {
  if (models.empty()) throw Error(ExitCode::Usage, "morph export: no models");
  if (names.size() != models.size() || weights.size() != models.size())
    throw Error(ExitCode::Usage, "morph export: " + std::to_string(models.size()) + " models, " +
                                     std::to_string(names.size()) + " names, " + std::to_string(weights.size()) +
                                     " weights (one each per model)");
  const CanonicalModel blended = blend(models, weights, true);  // validates the weights (DataErr)
  double sum = 0.0;
  for (const double w : weights) sum += w;

  const FishModel baseModel = fromCanonical(blended);
  const MeshData base = bodyMesh(baseModel);
  FromCanonicalOptions opt;
  opt.frame = blended.frame;
  auto unit = [](glm::vec3 n) {
    const float len = glm::length(n);
    return len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
  };
  // Per target: POSITION and NORMAL deltas (unit target normal - unit base normal), so a viewer that morphs the
  // shape also turns its shading (three.js, Blender and engines add the weighted normal deltas and renormalise).
  std::vector<std::vector<glm::vec3>> deltas, normalDeltas;
  for (const CanonicalModel* m : models) {
    const MeshData t = bodyMesh(fromCanonical(*m, opt));
    if (t.positions.size() != base.positions.size() || t.normals.size() != base.normals.size())
      throw Error(ExitCode::Software, "morph export: a target's vertex count differs from the base's");
    std::vector<glm::vec3> d(t.positions.size()), dn(t.normals.size());
    for (std::size_t i = 0; i < d.size(); ++i) d[i] = t.positions[i] - base.positions[i];
    for (std::size_t i = 0; i < dn.size(); ++i) dn[i] = unit(t.normals[i]) - unit(base.normals[i]);
    deltas.push_back(std::move(d));
    normalDeltas.push_back(std::move(dn));
  }

  Builder b;
  // Texture: the blend's photo-size body texture cropped to what the UVs reach (+1 px), UVs remapped to the crop.
  int material = -1;
  std::vector<glm::vec2> uvs = base.uvs;
  {
    tinygltf::Material mat;
    mat.name = "body";
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.7;
    const Image& tex = baseModel.bodyTexture;
    if (!tex.empty() && !uvs.empty()) {
      const int W = tex.width, H = tex.height;
      double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
      for (const glm::vec2 uv : uvs) {
        u0 = std::min(u0, static_cast<double>(uv.x) * W);
        u1 = std::max(u1, static_cast<double>(uv.x) * W);
        v0 = std::min(v0, static_cast<double>(uv.y) * H);
        v1 = std::max(v1, static_cast<double>(uv.y) * H);
      }
      const int x0 = std::clamp(static_cast<int>(std::floor(u0)) - 1, 0, W - 1);
      const int y0 = std::clamp(static_cast<int>(std::floor(v0)) - 1, 0, H - 1);
      const int x1 = std::clamp(static_cast<int>(std::ceil(u1)) + 1, x0 + 1, W);
      const int y1 = std::clamp(static_cast<int>(std::ceil(v1)) + 1, y0 + 1, H);
      Image crop(x1 - x0, y1 - y0, 4);
      for (int y = y0; y < y1; ++y)
        std::memcpy(crop.at(0, y - y0), tex.at(x0, y), static_cast<std::size_t>(x1 - x0) * 4);
      for (glm::vec2& uv : uvs)
        uv = glm::vec2(static_cast<float>((static_cast<double>(uv.x) * W - x0) / (x1 - x0)),
                       static_cast<float>((static_cast<double>(uv.y) * H - y0) / (y1 - y0)));
      const Bytes png = seg::encodePng(crop);
      tinygltf::Image img;
      img.name = "body";
      img.mimeType = "image/png";
      img.bufferView = b.view(png.data(), png.size(), 0);
      b.g.images.push_back(std::move(img));
      tinygltf::Sampler s;
      s.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
      s.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR_MIPMAP_LINEAR;
      s.wrapS = s.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
      b.g.samplers.push_back(s);
      tinygltf::Texture t;
      t.source = 0;
      t.sampler = 0;
      b.g.textures.push_back(t);
      mat.pbrMetallicRoughness.baseColorTexture.index = 0;
    }
    b.g.materials.push_back(std::move(mat));
    material = 0;
  }

  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = material;
  prim.attributes["POSITION"] = b.vec3(base.positions, true);
  std::vector<glm::vec3> normals(base.normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) normals[i] = unit(base.normals[i]);
  prim.attributes["NORMAL"] = b.vec3(normals, false);
  prim.attributes["TEXCOORD_0"] =
      b.accessor(b.view(uvs.data(), uvs.size() * sizeof(glm::vec2), TINYGLTF_TARGET_ARRAY_BUFFER),
                 TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC2, uvs.size());
  prim.indices = b.accessor(b.view(base.indices.data(), base.indices.size() * sizeof(std::uint32_t),
                                   TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER),
                            TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, base.indices.size());
  for (std::size_t k = 0; k < deltas.size(); ++k)
    prim.targets.push_back({{"POSITION", b.vec3(deltas[k], true)}, {"NORMAL", b.vec3(normalDeltas[k], false)}});

  tinygltf::Mesh mesh;
  mesh.name = "body";
  mesh.primitives.push_back(std::move(prim));
  for (const double w : weights) mesh.weights.push_back(w / sum);
  tinygltf::Value::Array nameValues;
  for (const std::string& n : names) nameValues.emplace_back(n);
  tinygltf::Value::Object extras;
  extras.emplace("targetNames", tinygltf::Value(std::move(nameValues)));
  mesh.extras = tinygltf::Value(std::move(extras));
  b.g.meshes.push_back(std::move(mesh));

  tinygltf::Node body;
  body.name = "body";
  body.mesh = 0;
  b.g.nodes.push_back(std::move(body));
  // Root: the viewer convention of model files (detail::setViewerFrame: +Y up, snout towards +Z, 0.3 m long).
  tinygltf::Node root;
  root.name = "fish";
  root.children = {0};
  detail::setViewerFrame(root, baseModel);
  b.g.nodes.push_back(std::move(root));
  tinygltf::Scene scene;
  scene.name = "fish scene";  // not the root node's name (three.js would rename the node "fish_1")
  scene.nodes = {1};
  b.g.scenes.push_back(std::move(scene));
  b.g.defaultScene = 0;
  while (b.g.buffers[0].data.size() % 4) b.g.buffers[0].data.push_back(0);
  b.g.asset.version = "2.0";
  b.g.asset.generator = "fishmodel " FISHMODEL_VERSION " (morph targets)";

  tinygltf::TinyGLTF writer;
  std::ostringstream out(std::ios::binary);
  if (!writer.WriteGltfSceneToStream(&b.g, out, /*prettyPrint=*/false, /*writeBinary=*/true) || !out)
    throw Error(ExitCode::Software, "morph export: tinygltf could not serialize the file");
  const std::string str = out.str();
  return Bytes(str.begin(), str.end());
}

void exportMorphTargets(const std::vector<const CanonicalModel*>& models, const std::vector<std::string>& names,
                        const std::vector<double>& weights, const std::filesystem::path& path) {
  const Bytes bytes = encodeMorphTargetsGlb(models, names, weights);
  writeFileAtomic(path, std::span<const std::uint8_t>(bytes));
}

}  // namespace fish::io
