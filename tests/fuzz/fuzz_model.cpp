// libFuzzer target: model files (.glb) through fish::io::decodeModelGlb, the byte-buffer core of io::loadModel.
// Contract checked: bad input throws fish::Error(DataErr) and nothing else; a file that loads can be saved again
// (encodeModelGlb of the loaded model and its rebuilt meshes, when the mesh builders accept it) and that file
// loads too.
// The mutator keeps the GLB container consistent most of the time: it mutates the JSON or BIN chunk on its own and
// rewrites the header and chunk lengths (and the CRCs of PNG textures in the BIN chunk) around it.
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "fuzz_support.h"
#include "geom/fish_model.h"
#include "io/model_file.h"

namespace {

using fish::fuzz::readLe32;
using fish::fuzz::writeLe32;

constexpr std::uint32_t k_json = 0x4E4F534A, k_bin = 0x004E4942;

struct Glb {
  std::vector<std::uint8_t> json, bin;
  bool hasBin = false;
};

bool splitGlb(const std::uint8_t* d, std::size_t n, Glb& g) {
  if (n < 20 || std::memcmp(d, "glTF", 4) != 0) return false;
  const std::size_t jlen = readLe32(d + 12);
  if (readLe32(d + 16) != k_json || jlen > n - 20) return false;
  g.json.assign(d + 20, d + 20 + jlen);
  std::size_t pos = 20 + jlen;
  if (n - pos >= 8 && readLe32(d + pos + 4) == k_bin) {
    const std::size_t blen = readLe32(d + pos);
    if (blen > n - pos - 8) return false;
    g.bin.assign(d + pos + 8, d + pos + 8 + blen);
    g.hasBin = true;
  }
  return true;
}

std::size_t padded(std::size_t n) { return (n + 3) & ~std::size_t{3}; }

std::size_t joinGlb(const Glb& g, std::uint8_t* out, std::size_t maxSize) {
  const std::size_t total = 20 + padded(g.json.size()) + (g.hasBin ? 8 + padded(g.bin.size()) : 0);
  if (total > maxSize) return 0;
  std::memcpy(out, "glTF", 4);
  writeLe32(out + 4, 2);
  writeLe32(out + 8, static_cast<std::uint32_t>(total));
  writeLe32(out + 12, static_cast<std::uint32_t>(padded(g.json.size())));
  writeLe32(out + 16, k_json);
  std::memcpy(out + 20, g.json.data(), g.json.size());
  std::memset(out + 20 + g.json.size(), ' ', padded(g.json.size()) - g.json.size());
  std::size_t pos = 20 + padded(g.json.size());
  if (g.hasBin) {
    writeLe32(out + pos, static_cast<std::uint32_t>(padded(g.bin.size())));
    writeLe32(out + pos + 4, k_bin);
    if (!g.bin.empty()) std::memcpy(out + pos + 8, g.bin.data(), g.bin.size());
    std::memset(out + pos + 8 + g.bin.size(), 0, padded(g.bin.size()) - g.bin.size());
  }
  return total;
}

// Mutates one part in place with room to grow up to `room` bytes.
void mutatePart(std::vector<std::uint8_t>& part, std::size_t room) {
  const std::size_t size = part.size();
  part.resize(size + room + 1);  // never an empty buffer
  part.resize(LLVMFuzzerMutate(part.data(), size, size + room));
}

}  // namespace

extern "C" std::size_t LLVMFuzzerCustomMutator(std::uint8_t* data, std::size_t size, std::size_t maxSize,
                                               unsigned seed) {
  Glb g;
  if (seed % 16 == 0 || !splitGlb(data, size, g)) return LLVMFuzzerMutate(data, size, maxSize);
  const std::size_t fixed = 20 + 3 + (g.hasBin ? 8 + 3 : 0);
  if (maxSize <= fixed + g.json.size() + g.bin.size()) return LLVMFuzzerMutate(data, size, maxSize);
  const std::size_t room = maxSize - fixed - g.json.size() - g.bin.size();
  if (seed % 4 != 3 || !g.hasBin) {
    mutatePart(g.json, room);
  } else {
    mutatePart(g.bin, room);
    if (seed % 32 != 7) fish::fuzz::fixAllPngCrcs(g.bin.data(), g.bin.size());
  }
  const std::size_t n = joinGlb(g, data, maxSize);
  return n ? n : LLVMFuzzerMutate(data, size, maxSize);
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fish::FishModel model;
  try {
    model = fish::io::decodeModelGlb(std::span(data, size), "fuzz.glb");
  } catch (const fish::Error& e) {
    fish::fuzz::expectDataError(e);
    return 0;
  }
  fish::MeshData body;
  std::vector<fish::FinMesh> fins;
  try {
    body = fish::bodyMesh(model);
    fins = fish::finMeshes(model);
  } catch (const fish::Error&) {
    return 0;  // allowed: saveModel reports what the mesh builders throw (e.g. a fin outline that is not simple)
  }
  std::vector<std::uint8_t> again;
  try {
    again = fish::io::encodeModelGlb(model, body, fins);
  } catch (const fish::Error& e) {
    fish::fuzz::contractBroken("a loaded model cannot be saved again", e.what());
  }
  try {
    fish::io::decodeModelGlb(again, "fuzz-resaved.glb");
  } catch (const fish::Error& e) {
    fish::fuzz::contractBroken("a re-saved model does not load", e.what());
  }
  return 0;
}
