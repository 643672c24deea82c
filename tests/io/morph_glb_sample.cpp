// Writes a morph-target export of three synthetic database fish into the folder given on the command line, for the
// glTF validator test (gltf_validate.mjs) and the three.js loader check.
#include <cstdio>
#include <filesystem>

#include "../geom/blend_test_util.h"
#include "geom/error.h"
#include "io/morph_export.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: morph_glb_sample OUT_DIR\n");
    return 64;
  }
  try {
    using fish::test::SynthFish;
    const fish::CanonicalModel a = fish::toCanonical(fish::test::synthModel({}));
    const fish::CanonicalModel b = fish::toCanonical(fish::test::synthModel(SynthFish{.exponent = 4.0, .red = 40}));
    const fish::CanonicalModel c =
        fish::toCanonical(fish::test::synthModel(SynthFish{.egg = 0.6, .pectoral = true, .red = 120}));
    std::filesystem::create_directories(argv[1]);
    fish::io::exportMorphTargets({&a, &b, &c}, {"round", "boxy", "egg"}, {0.5, 0.3, 0.2},
                                 std::filesystem::path(argv[1]) / "morph_targets.glb");
  } catch (const fish::Error& e) {
    std::fprintf(stderr, "morph_glb_sample: %s\n", e.what());
    return e.exitStatus();
  }
  return 0;
}
