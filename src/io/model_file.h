#pragma once
// Model files (*.glb): a fish::FishModel as glTF 2.0 binary, viewable in any glTF viewer and reopened editable by
// fishmodel. Written atomically (io::writeFileAtomic); read through a loader that trusts nothing in the file.
//
// What a viewer sees (glTF frames: y up, metres):
//  - scene 0 ("fish scene") has one root node "fish" whose rotation, scale and translation put the model in the
//    viewer convention: +Y up, the snout towards +Z (glTF's forward), the body axis along Z (the photo's tilt
//    undone), the axis midpoint at the origin, params.lengthMetres long (default 0.3 m, `build --length`); the
//    photographed flank is the fish's right side (-X) when it faces right, its left (+X) when it faces left. asset.generator is "fishmodel VERSION". Under it one node + mesh per part: "body", then each fin by part name
//    ("dorsal", "pectoral", ...), and "<name>_twin" for the mirrored far-side copy of a paired fin; with an eye (and
//    params.eyes) "eye" and "eye_twin" after the body (fish::eyeMeshes).
//  - Each mesh has one triangle primitive: POSITION (float VEC3, world frame of fish_model.h, photo pixels, with
//    min/max), NORMAL (unit float VEC3), TEXCOORD_0 (float VEC2), indices (UNSIGNED_INT).
//  - Materials: "body" (OPAQUE, single-sided; the eyes use it too) and one per fin (alphaMode MASK, cutoff 0.5,
//    single-sided: every mesh is a closed solid; a twin shares its fin's material). baseColorTexture is an embedded
//    PNG (bufferView, image/png): the part's photo-size RGBA texture with the colours under its transparent texels
//    filled (fish::fillTransparentColors; alpha unchanged; built models have them already) cropped to the
//    rectangle that holds every non-zero pixel and every texel the part's UVs can sample (plus one pixel), with the
//    UVs remapped to the crop. Pixels outside the crop are all zero, so the crop offset rebuilds the photo-size
//    texture exactly. A part without a texture gets a plain white material.
//
// What fishmodel reads back: asset.extras.fishmodel (the same object is also in scenes[0].extras.fishmodel, where
// Blender keeps it: a file re-exported from Blender with Include > Custom Properties is read from there, its images
// found by name when Blender reordered them), every editable parameter in photo pixels, doubles written
// shortest-round-trip so they load bit-exact (version 1):
//   { "version": 1, "photo": {"width": W, "height": H},
//     "params": {"sections", "section_points", "section_samples", "body_spline_points", "fin_spline_points",
//                "depth_ratio", "depth_scale", "head_override": "auto"|"right"|"left",
//                "tilt_override_degrees": "auto"|number, ["fin_kind_spline_points": {KIND: N}],
//                ["depth_profile": "paper"|"natural"], ["eyes": bool], ["length_m": metres]},
//     "body": {"outline": [[x, y], ...], "fit_error": [mean, max],
//              "axis": {"tail": [x, y], "snout": [x, y], "head_right": bool, "tilt_degrees": number},
//              "sections": [{"s", "center": [x, y], "a", "b", "shape": [[u, v], ...]}, ...], "texture": TEX},
//     "fins": [{"kind": "dorsal"|..., "outline": [[x, y], ...], "fit_error": [mean, max], "base": [[x, y], [x, y]],
//               "depth", "paired": bool, "settings": {"along", "up", "opening_degrees", "tilt_degrees",
//               ["thickness_percent"]}, "texture": TEX}, ...],
//     ["eye": {"center": [x, y], "radius": r}] }
//   [...]: optional, written only when not the default (depth_profile "paper", eyes true, length_m 0.3, thickness_percent
//   kDefaultFinThicknessPercent, no eye), so files from before they existed load with the defaults.
//   TEX = "none" | {"image": index into glTF images, "offset": [x, y], "size": [w, h]} (crop rectangle, photo px).
// At most one fin per fin kind (what buildModel makes from a Project). The meshes in the file are derived data
// (fish::bodyMesh / fish::finMeshes of those parameters) for viewers; the loader validates them but rebuilds
// nothing from them. tinygltf 2.7.0 writes an empty array as null, so a model without fins has "fins": null; the
// loader takes null or [] as no fins. Saving is deterministic: save -> load -> save gives the same bytes.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "geom/fish_model.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"

namespace fish::io {

inline constexpr int kModelVersion = 1;
inline constexpr std::uint64_t kMaxModelFileBytes = std::uint64_t{256} << 20;  // 256 MiB
// Memory budget of a model's textures as decoded: each textured part (body, fins) holds a photo-size RGBA image
// (4 bytes per photo pixel), whatever its crop in the file. Checked on the declared sizes before any texture is
// decoded, when saving (so every file written loads) and by `build` before it segments: 7 textured parts fit up
// to a 14-megapixel photo, two at the 50 MP photo limit. `render` holds about 3.2 times this (the textures, their
// mipmapped GL copies and one being prepared): about 1.3 GB at the budget.
inline constexpr std::uint64_t kMaxModelTextureBytes = std::uint64_t{384} << 20;  // 384 MiB

// DataErr "<what>: N textures of WxH take M MiB decoded, more than the limit of ..." when `textures` photo-size
// RGBA textures of a width x height photo are over kMaxModelTextureBytes.
void checkModelTextureBudget(int width, int height, std::size_t textures, const std::string& what);

// The .glb bytes of `model` with the given meshes (from fish::bodyMesh / fish::finMeshes of the same model; an
// empty mesh is left out). Throws fish::Error(Software) for a model or mesh that could not be loaded back (NaN,
// counts that do not match the params, a texture that is not photo-size RGBA, a fin mesh without its fin, ...), and
// DataErr for textures over kMaxModelTextureBytes: every file written loads.
std::vector<std::uint8_t> encodeModelGlb(const FishModel& model, const MeshData& body,
                                         const std::vector<FinMesh>& fins);

// Parses .glb bytes (at most kMaxModelFileBytes). `what` names the source in messages. Throws
// fish::Error(DataErr, "<what>: <problem>") for anything wrong, naming the GLB field or JSON path at fault, and
// never any other exception type. Checked, in this order: the GLB container (magic, version 2, total length equal
// to the data, JSON chunk then at most one BIN chunk, each inside the file); the JSON (syntax, at most 64 levels
// deep and 1e6 values, at most 4096 of each glTF object kind); URIs (none or data: only, so no file is ever
// opened) and the buffer/bufferView ranges tinygltf reads while loading; then, after tinygltf has parsed it, every
// index and byte range, component types and counts, finite float data and indices inside their vertices; last
// the fishmodel extras (every field present and typed, finite, the photo within the image limits of
// seg/image_io.h, the textures it declares within kMaxModelTextureBytes before any is decoded, counts matching the
// params, params in the ranges of fish::checkParams, version 1) and the textures (PNG headers checked before
// decoding by fish::seg).
// A file another program wrote (asset.generator not "fishmodel ..."; e.g. Blender's exporter, which keeps the
// parameters in the scene's extras) is loaded only when its meshes are the ones the parameters make: each part's
// mesh node by name, its vertices placed by the node transforms within kMeshTolerance * params.lengthMetres of ours
// (as point sets); else DataErr saying which part was edited, renamed or deleted.
inline constexpr double kMeshTolerance = 1e-4;
FishModel decodeModelGlb(std::span<const std::uint8_t> bytes, const std::string& what);

// Computes the meshes (fish::bodyMesh, fish::finMeshes) and writes the file atomically: the old file stays intact
// on any failure (CantCreate/IoErr from writeFileAtomic, Software from encodeModelGlb, whatever the mesh builders
// throw). The second form takes meshes the caller already has.
void saveModel(const FishModel& model, const std::filesystem::path& path);
void saveModel(const FishModel& model, const MeshData& body, const std::vector<FinMesh>& fins,
               const std::filesystem::path& path);

// NoInput when the file is missing, not a regular file or unreadable; DataErr when it is larger than
// kMaxModelFileBytes or is not a valid fishmodel .glb (see decodeModelGlb; a file whose 12-byte GLB header is
// wrong is refused after reading its first 4 KiB).
FishModel loadModel(const std::filesystem::path& path);

}  // namespace fish::io
