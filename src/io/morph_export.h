#pragma once
// Export of a blend as a glTF 2.0 binary with morph targets: ONE body mesh with the shared canonical topology
// (K_c sections x S ring samples + 2 apexes, fish::bodyMesh of fromCanonical), whose base is the weighted blend
// and which carries every database model as a morph target (POSITION deltas relative to the base). Any glTF viewer
// can then play with the weights; mesh.weights = the given weights, mesh.extras.targetNames = the names (Blender
// and three.js read target names from there). Not a fishmodel model file (loadModel refuses it).
#include <filesystem>
#include <string>
#include <vector>

#include "geom/blend.h"

namespace fish::io {

// The deltas of target i are bodyMesh(fromCanonical(*models[i], frame)) - base, with base =
// bodyMesh(fromCanonical(blend(models, weights, true), frame)) in the frame of the blend (largest weight).
// mesh.weights = weights / sum(weights), so base + sum_i w_i delta_i = sum_i w_i target_i ~ the blend's own mesh (exact
// but for the apexes and the blended depth scale). The material is the blend's body texture (cropped PNG), as in model
// files; the root node "fish" scales the base to 1 unit and centres it.
// Throws fish::Error(Usage) for empty models or size mismatches of names/weights, DataErr for bad weights (see
// fish::blend), CantCreate/IoErr from the atomic write.
void exportMorphTargets(const std::vector<const CanonicalModel*>& models, const std::vector<std::string>& names,
                        const std::vector<double>& weights, const std::filesystem::path& path);

// The .glb bytes of the same (for tests and callers that write themselves).
std::vector<std::uint8_t> encodeMorphTargetsGlb(const std::vector<const CanonicalModel*>& models,
                                                const std::vector<std::string>& names,
                                                const std::vector<double>& weights);

}  // namespace fish::io
