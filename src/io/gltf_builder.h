#pragma once
// Private to fish_io (.cpp files only): appending binary data to a tinygltf::Model that has one buffer, for the
// writers of model files and morph-target exports.
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <tiny_gltf.h>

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

}  // namespace fish::io::detail
