#pragma once
// Private to fish_io (.cpp files only): appending binary data to a tinygltf::Model that has one buffer, for the
// writers of model files and morph-target exports.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/mat3x3.hpp>
#include <tiny_gltf.h>

#include "geom/fish_model.h"

namespace fish::io::detail {

// Appends `bytes` bytes to buffer 0 as a new buffer view starting 4-aligned (floats, uint32 indices);
// target is GL_ARRAY_BUFFER / GL_ELEMENT_ARRAY_BUFFER, or 0 for none. Returns the view's index.
inline int addBufferView(tinygltf::Model& g, const void* data, std::size_t bytes, int target) {
  std::vector<unsigned char>& bin = g.buffers[0].data;
  while (bin.size() % 4 != 0) bin.push_back(0);
  tinygltf::BufferView v;
  v.buffer = 0;
  v.byteOffset = bin.size();
  v.byteLength = bytes;
  v.target = target;
  const auto* p = static_cast<const std::uint8_t*>(data);
  bin.insert(bin.end(), p, p + bytes);
  g.bufferViews.push_back(std::move(v));
  return static_cast<int>(g.bufferViews.size() - 1);
}

// Adds an accessor of `count` elements over view `view`; returns its index.
inline int addAccessor(tinygltf::Model& g, int view, int componentType, int type, std::size_t count,
                       std::vector<double> min = {}, std::vector<double> max = {}) {
  tinygltf::Accessor a;
  a.bufferView = view;
  a.componentType = componentType;
  a.type = type;
  a.count = count;
  a.minValues = std::move(min);
  a.maxValues = std::move(max);
  g.accessors.push_back(std::move(a));
  return static_cast<int>(g.accessors.size() - 1);
}

// The root node's transform of a model file (and a morph export): the meshes stay in the model's world frame
// (photo pixels, y up), and the node puts the fish in the viewer convention: +Y up, the snout towards +Z (glTF's
// forward), the body axis along Z (the photo's tilt undone), the axis midpoint at the origin, the axis length scaled
// to params.lengthMetres. The photographed flank (world +z) is the fish's right side when it faces right in the photo
// and lands at -X (glTF's +X is the model's left), its left side (+X) when it faces left.
inline void setViewerFrame(tinygltf::Node& root, const FishModel& m) {
  const glm::dvec3 tail = photoToWorld(m, m.axis.tail), snout = photoToWorld(m, m.axis.snout);
  const double len = glm::length(snout - tail);
  if (!(len > 0.0)) return;
  const glm::dvec3 d = (snout - tail) / len;                                       // -> +Z
  const glm::dvec3 u = (d.x >= 0.0 ? 1.0 : -1.0) * glm::dvec3(-d.y, d.x, 0.0);      // in-plane up -> +Y
  const glm::dvec3 w = glm::cross(u, d);                                           // -> +X
  const glm::dmat3 R = glm::transpose(glm::dmat3(w, u, d));  // rows w, u, d
  const glm::dquat q = glm::normalize(glm::quat_cast(R));
  const double s = m.params.lengthMetres / len;
  const glm::dvec3 t = -(R * (s * 0.5 * (tail + snout)));
  root.rotation = {q.x, q.y, q.z, q.w};
  root.scale = {s, s, s};
  root.translation = {t.x, t.y, t.z};
}

}  // namespace fish::io::detail
