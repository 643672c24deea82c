// Writes sample model files for the glTF validator test (tests/io/CMakeLists.txt): a model built by
// fish::buildModel from a synthetic project (body + dorsal, caudal and a paired pectoral fin) and a hand-made one
// without fins or textures.
//   model_glb_sample OUT_DIR
#include <cstdio>
#include <filesystem>

#include "geom/error.h"
#include "io/model_file.h"
#include "io_test_model.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 64;
  }
  try {
    const std::filesystem::path dir = argv[1];
    std::filesystem::create_directories(dir);
    fish::io::saveModel(fish::io::test::makeBuiltModel(), dir / "synthetic_fish.glb");
    fish::io::saveModel(fish::io::test::makeHandModel(), fish::io::test::tetrahedron(20, 15, 5), {},
                        dir / "no_fins.glb");
    std::printf("wrote %s/synthetic_fish.glb and no_fins.glb\n", dir.string().c_str());
  } catch (const fish::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return e.exitStatus();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 70;
  }
  return 0;
}
