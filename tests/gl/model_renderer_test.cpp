// ModelRenderer on synthetic meshes: silhouettes against a CPU rasterizer of the same triangles (pixel-centre rule),
// the photo-frame pixel mapping, fin alpha testing, analytic shading of a flat face, incremental uploads, overlays
// and GL state restoration.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <glm/geometric.hpp>

#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "gl_test_context.h"

namespace fish::gl::test {
namespace {

// Axis-aligned box, 24 vertices (flat faces), counter-clockwise from outside; uvs = photo position / photo size.
MeshData boxMesh(glm::vec3 lo, glm::vec3 hi, glm::ivec2 photo) {
  MeshData m;
  const glm::vec3 c = 0.5f * (lo + hi), h = 0.5f * (hi - lo);
  const glm::vec3 X(h.x, 0, 0), Y(0, h.y, 0), Z(0, 0, h.z);
  // (normal, t1, t2) with t1 x t2 along the normal.
  const std::array<std::array<glm::vec3, 3>, 6> faces = {
      {{X, Y, Z}, {-X, Z, Y}, {Y, Z, X}, {-Y, X, Z}, {Z, X, Y}, {-Z, Y, X}}};
  for (const auto& f : faces) {
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    const glm::vec3 centre = c + f[0];
    for (const glm::vec2 s : {glm::vec2(-1, -1), glm::vec2(1, -1), glm::vec2(1, 1), glm::vec2(-1, 1)}) {
      const glm::vec3 p = centre + s.x * f[1] + s.y * f[2];
      m.positions.push_back(p);
      m.normals.push_back(glm::normalize(f[0]));
      m.uvs.push_back({p.x / float(photo.x), (float(photo.y) - p.y) / float(photo.y)});
    }
    for (std::uint32_t i : {0u, 1u, 2u, 0u, 2u, 3u}) m.indices.push_back(base + i);
  }
  return m;
}

// Closed tetrahedron, one vertex per corner (smooth normals from the centroid).
MeshData tetrahedron(const std::array<glm::vec3, 4>& v, glm::ivec2 photo) {
  MeshData m;
  const glm::vec3 centroid = 0.25f * (v[0] + v[1] + v[2] + v[3]);
  for (const glm::vec3& p : v) {
    m.positions.push_back(p);
    m.normals.push_back(glm::normalize(p - centroid));
    m.uvs.push_back({p.x / float(photo.x), (float(photo.y) - p.y) / float(photo.y)});
  }
  const std::array<std::array<std::uint32_t, 3>, 4> faces = {{{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}};
  for (auto f : faces) {
    // Orient outward.
    const glm::vec3 n = glm::cross(v[f[1]] - v[f[0]], v[f[2]] - v[f[0]]);
    if (glm::dot(n, v[f[0]] - centroid) < 0) std::swap(f[1], f[2]);
    m.indices.insert(m.indices.end(), f.begin(), f.end());
  }
  return m;
}

// A flat fin quad in the plane z = `z`, both windings, uvs = photo position / photo size.
FinMesh finQuad(Part kind, glm::vec2 lo, glm::vec2 hi, float z, glm::ivec2 photo) {
  FinMesh f;
  f.kind = kind;
  for (const glm::vec2 p : {lo, glm::vec2(hi.x, lo.y), hi, glm::vec2(lo.x, hi.y)}) {
    f.mesh.positions.push_back({p, z});
    f.mesh.normals.push_back({0, 0, 1});
    f.mesh.uvs.push_back({p.x / float(photo.x), (float(photo.y) - p.y) / float(photo.y)});
  }
  f.mesh.indices = {0, 1, 2, 0, 2, 3, 0, 2, 1, 0, 3, 2};
  return f;
}

struct Oracle {
  Mask mask;
  Mask nearEdge;  // pixel centres within kEdgeEps of a projected edge: either answer is right there
};

// llvmpipe snaps vertices to 1/256 px (8 subpixel bits), which moves an edge by less than this.
constexpr float kEdgeEps = 1.0f / 64.0f;

float edgeDistance(glm::vec2 p, glm::vec2 a, glm::vec2 b) {
  const glm::vec2 ab = b - a;
  const float len2 = glm::dot(ab, ab);
  const float t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
  return glm::length(p - (a + t * ab));
}

// CPU rasterizer: a pixel is inside when its centre is inside any triangle (either winding; edge functions).
Oracle rasterize(const std::vector<const MeshData*>& meshes, const CameraMatrices& cam, glm::ivec2 size) {
  Oracle o{Mask(size.x, size.y), Mask(size.x, size.y)};
  for (const MeshData* m : meshes) {
    for (std::size_t t = 0; t + 2 < m->indices.size(); t += 3) {
      glm::vec2 v[3];
      for (int k = 0; k < 3; ++k)
        v[k] = glm::vec2(worldToPixel(cam, size, m->positions[m->indices[t + std::size_t(k)]]));
      const float area = (v[1].x - v[0].x) * (v[2].y - v[0].y) - (v[1].y - v[0].y) * (v[2].x - v[0].x);
      if (std::abs(area) < 1e-9f) continue;
      const int x0 = std::max(0, int(std::floor(std::min({v[0].x, v[1].x, v[2].x}))) - 1);
      const int x1 = std::min(size.x - 1, int(std::ceil(std::max({v[0].x, v[1].x, v[2].x}))) + 1);
      const int y0 = std::max(0, int(std::floor(std::min({v[0].y, v[1].y, v[2].y}))) - 1);
      const int y1 = std::min(size.y - 1, int(std::ceil(std::max({v[0].y, v[1].y, v[2].y}))) + 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const glm::vec2 p(float(x) + 0.5f, float(y) + 0.5f);
          float e[3];
          for (int k = 0; k < 3; ++k) {
            const glm::vec2 a = v[k], b = v[(k + 1) % 3];
            e[k] = ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) * (area > 0 ? 1.0f : -1.0f);
          }
          if (e[0] >= 0 && e[1] >= 0 && e[2] >= 0) o.mask.set(x, y, true);
          for (int k = 0; k < 3; ++k)
            if (edgeDistance(p, v[k], v[(k + 1) % 3]) < kEdgeEps) o.nearEdge.set(x, y, true);
        }
    }
  }
  return o;
}

struct Comparison {
  std::size_t mismatches = 0, offEdge = 0, covered = 0;
};

Comparison compare(const Mask& gpu, const Oracle& cpu) {
  Comparison c;
  for (std::size_t i = 0; i < gpu.data.size(); ++i) {
    c.covered += cpu.mask.data[i] != 0;
    if (gpu.data[i] != cpu.mask.data[i]) {
      ++c.mismatches;
      c.offEdge += cpu.nearEdge.data[i] == 0;
    }
  }
  return c;
}

std::size_t countColor(const Image& img, glm::vec3 color, int tol) {
  std::size_t n = 0;
  for (int i = 0; i < img.width * img.height; ++i) {
    const std::uint8_t* p = img.pixels.data() + std::size_t(i) * 4;
    bool match = true;
    for (int c = 0; c < 3; ++c) match &= std::abs(int(p[c]) - int(std::lround(color[c] * 255.0f))) <= tol;
    n += match;
  }
  return n;
}

class ModelRendererTest : public GlTest {};

TEST_F(ModelRendererTest, SideViewBoxLandsOnExactPhotoPixels) {
  const glm::ivec2 photo(64, 48);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  r.setBodyMesh(boxMesh({10, 5, -4}, {20, 15, 4}, photo));
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.silhouette = true;
  r.render(target, ViewParams::photoFrame(), style);
  const Mask m = readSilhouette(target);
  ASSERT_EQ(m.width, photo.x);
  ASSERT_EQ(m.height, photo.y);
  // World x in [10, 20], y in [5, 15] -> columns 10..19, rows (H - 15)..(H - 6), top row first.
  for (int y = 0; y < photo.y; ++y)
    for (int x = 0; x < photo.x; ++x) {
      const bool inside = x >= 10 && x <= 19 && y >= photo.y - 15 && y <= photo.y - 6;
      ASSERT_EQ(m.at(x, y), inside) << "pixel " << x << "," << y;
    }
  EXPECT_EQ(m.area(), 100u);

  // Scaled frame (--size), non-uniform: 3x wide, 2x high.
  RenderTarget big = RenderTarget::create({photo.x * 3, photo.y * 2});
  r.render(big, ViewParams::photoFrame(), style);
  const Mask b = readSilhouette(big);
  for (int y = 0; y < b.height; ++y)
    for (int x = 0; x < b.width; ++x) {
      const bool inside = x >= 30 && x <= 59 && y >= 2 * (photo.y - 15) && y <= 2 * (photo.y - 5) - 1;
      ASSERT_EQ(b.at(x, y), inside) << "scaled pixel " << x << "," << y;
    }
}

TEST_F(ModelRendererTest, SilhouetteMatchesCpuRasterizer) {
  const glm::ivec2 photo(160, 120);
  const MeshData tet = tetrahedron({glm::vec3(20.3f, 10.7f, -9.1f), glm::vec3(140.2f, 30.9f, 4.4f),
                                    glm::vec3(70.6f, 110.1f, 12.3f), glm::vec3(90.45f, 50.2f, 30.7f)},
                                   photo);
  // Axis-aligned boxes on pixel boundaries: no pixel centre is near an edge, so the budget there is 0.
  const MeshData boxA = boxMesh({3, 4, -5}, {41, 27, 5}, photo);
  const MeshData boxB = boxMesh({100, 80, -20}, {151, 115, 10}, photo);
  // Random triangle soup.
  MeshData soup;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> ux(0.0f, float(photo.x)), uy(0.0f, float(photo.y)), uz(-30.0f, 30.0f);
  for (int t = 0; t < 40; ++t)
    for (int k = 0; k < 3; ++k) {
      soup.positions.push_back({ux(rng), uy(rng), uz(rng)});
      soup.normals.push_back({0, 0, 1});
      soup.uvs.push_back({0, 0});
      soup.indices.push_back(std::uint32_t(soup.positions.size() - 1));
    }

  ModelRenderer r;
  r.setPhotoFrame(photo);
  RenderStyle style;
  style.silhouette = true;
  struct Case {
    const char* name;
    const MeshData* mesh;
    ViewParams view;
    glm::ivec2 size;
  };
  OrbitCamera threeQuarter;
  threeQuarter.yawDegrees = 40.0f;
  threeQuarter.pitchDegrees = 25.0f;
  threeQuarter.target = {80, 60, 0};
  threeQuarter.distance = 400.0f;
  OrbitCamera topOrtho = threeQuarter;
  topOrtho.yawDegrees = 0.0f;
  topOrtho.pitchDegrees = 90.0f;
  topOrtho.perspective = false;
  const std::vector<Case> cases = {
      {"tetrahedron side", &tet, ViewParams::photoFrame(), photo},
      {"tetrahedron side 2.3x", &tet, ViewParams::photoFrame(), {368, 170}},
      {"tetrahedron three-quarter", &tet, ViewParams::fromOrbit(threeQuarter), {200, 150}},
      {"tetrahedron top", &tet, ViewParams::fromOrbit(topOrtho), {150, 150}},
      {"box A side", &boxA, ViewParams::photoFrame(), photo},
      {"box B side", &boxB, ViewParams::photoFrame(), photo},
      {"soup side", &soup, ViewParams::photoFrame(), photo},
      {"soup three-quarter", &soup, ViewParams::fromOrbit(threeQuarter), {240, 180}},
  };
  for (const Case& c : cases) {
    r.setBodyMesh(*c.mesh);
    RenderTarget target = RenderTarget::create(c.size);
    r.render(target, c.view, style);
    const Mask gpu = readSilhouette(target);
    const CameraMatrices cam = cameraMatrices(c.view, c.size, photo, r.bounds());
    const Comparison cmp = compare(gpu, rasterize({c.mesh}, cam, c.size));
    std::printf("%-28s covered %6zu, mismatches %zu (off an edge: %zu)\n", c.name, cmp.covered, cmp.mismatches,
                cmp.offEdge);
    EXPECT_GT(cmp.covered, 50u) << c.name;
    // Budget: a mismatch may only sit on an edge (its centre within 1/64 px: tie-break and vertex snapping), and
    // there are few of them (llvmpipe 22.3: at most 1 per case here, always on an edge; none for the boxes).
    EXPECT_EQ(cmp.offEdge, 0u) << c.name;
    EXPECT_LE(cmp.mismatches, 2u + cmp.covered / 1000) << c.name;
    if (c.mesh != &tet && c.mesh != &soup) {
      EXPECT_EQ(cmp.mismatches, 0u) << c.name;
    }
  }
}

TEST_F(ModelRendererTest, FinsAreAlphaTestedAndBodyOnlyLeavesThemOut) {
  const glm::ivec2 photo(80, 60);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  r.setBodyMesh(boxMesh({10, 10, -5}, {30, 30, 5}, photo));
  const FinMesh fin = finQuad(Part::Dorsal, {40, 10}, {70, 50}, 0.0f, photo);
  r.setFinMeshes(std::span<const FinMesh>(&fin, 1));
  // Fin texture: opaque only in a checker of 5x5 photo-pixel cells (alpha 255 / 0), colours arbitrary.
  Image tex(photo.x, photo.y, 4, 0);
  for (int y = 0; y < photo.y; ++y)
    for (int x = 0; x < photo.x; ++x) {
      std::uint8_t* p = tex.at(x, y);
      p[0] = 200, p[1] = 100, p[2] = 50;
      p[3] = ((x / 5 + y / 5) % 2 == 0) ? 255 : 0;
    }
  r.setFinTexture(0, tex);
  EXPECT_EQ(r.finCount(), 1u);

  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.silhouette = true;
  r.render(target, ViewParams::photoFrame(), style);
  const Mask m = readSilhouette(target);
  for (int y = 0; y < photo.y; ++y)
    for (int x = 0; x < photo.x; ++x) {
      const int wy = photo.y - 1 - y;  // world row of the pixel centre (wy + 0.5)
      const bool body = x >= 10 && x < 30 && wy >= 10 && wy < 30;
      const bool finQuadCovers = x >= 40 && x < 70 && wy >= 10 && wy < 50;
      const bool opaque = tex.at(x, y)[3] >= 128;
      ASSERT_EQ(m.at(x, y), body || (finQuadCovers && opaque)) << x << "," << y;
    }
  style.bodyOnly = true;
  r.render(target, ViewParams::photoFrame(), style);
  EXPECT_EQ(readSilhouette(target).area(), 400u);

  // Shaded: discarded fin texels show the background.
  RenderStyle shaded;
  shaded.background = {0.0f, 0.0f, 1.0f, 1.0f};
  r.render(target, ViewParams::photoFrame(), shaded);
  const Image img = target.readRgba();
  // Photo pixel (42, 22) is an opaque checker cell of the fin, (47, 22) a transparent one.
  ASSERT_EQ(tex.at(42, 22)[3], 255);
  ASSERT_EQ(tex.at(47, 22)[3], 0);
  EXPECT_NE(img.at(42, 22)[2], 255) << "opaque fin texel is drawn";
  EXPECT_EQ(img.at(47, 22)[2], 255) << "discarded fin texel shows the background";
  EXPECT_EQ(img.at(47, 22)[0], 0);
}

// Lambert + Blinn-Phong of a flat face, as model.frag computes it (viewer at infinity, Schlick's x / (n - n x + x)
// for the specular power).
glm::vec3 shadeFlat(glm::vec3 albedo, glm::vec3 n, glm::vec3 toViewer, const RenderStyle& s, glm::vec3 lightWorld) {
  const glm::vec3 l = glm::normalize(lightWorld);
  const float diffuse = std::max(glm::dot(n, l), 0.0f);
  const glm::vec3 h = glm::normalize(l + toViewer);
  const float x = std::max(glm::dot(n, h), 0.0f);
  const float spec = diffuse > 0 ? x / (s.shininess - s.shininess * x + x) : 0.0f;
  return glm::min(albedo * (s.ambient + s.lightColor * diffuse) + s.specular * s.lightColor * spec, glm::vec3(1.0f));
}

TEST_F(ModelRendererTest, ShadedFaceMatchesAnalyticLighting) {
  const glm::ivec2 photo(64, 48);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  r.setBodyMesh(boxMesh({8, 8, -6}, {40, 40, 6}, photo));
  Image tex(photo.x, photo.y, 4, 0);
  for (int y = 0; y < photo.y; ++y)
    for (int x = 0; x < photo.x; ++x) {
      std::uint8_t* p = tex.at(x, y);
      p[0] = 180, p[1] = 120, p[2] = 60, p[3] = (x >= 8 && x < 40 && y >= 8 && y < 40) ? 255 : 0;
    }
  r.setBodyTexture(tex);
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  r.render(target, ViewParams::photoFrame(), style);
  const Image img = target.readRgba();
  // Side view: the +z face, normal towards the viewer; light in view space = world space here.
  const glm::vec3 expected =
      shadeFlat(glm::vec3(180, 120, 60) / 255.0f, {0, 0, 1}, {0, 0, 1}, style, style.lightDirection);
  const std::uint8_t* centre = img.at(24, photo.y - 24);
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(int(centre[c]), int(std::lround(expected[c] * 255.0f)), 1) << "channel " << c;
  // Background where nothing is drawn.
  EXPECT_EQ(int(img.at(2, 2)[0]), int(std::lround(style.background.r * 255.0f)));

  // Untextured: albedo.
  style.textured = false;
  r.render(target, ViewParams::photoFrame(), style);
  const glm::vec3 flat = shadeFlat(style.albedo, {0, 0, 1}, {0, 0, 1}, style, style.lightDirection);
  EXPECT_NEAR(int(target.readRgba().at(24, photo.y - 24)[1]), int(std::lround(flat.g * 255.0f)), 1);

  // Seen from behind (yaw 180), the camera sees the -z face, lit the same way by the camera-following light.
  OrbitCamera back;
  back.yawDegrees = 180.0f;
  back.perspective = false;
  back.target = {24, 24, 0};
  back.distance = 100.0f;
  style.textured = true;
  r.render(target, ViewParams::fromOrbit(back), style);
  const Image backImage = target.readRgba();  // keep it alive: `b` points into it
  const std::uint8_t* b = backImage.at(32, 24);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(int(b[c]), int(std::lround(expected[c] * 255.0f)), 1) << "back " << c;
}

TEST_F(ModelRendererTest, FinsAreLitFromBothSides) {
  const glm::ivec2 photo(64, 48);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  FinMesh fin = finQuad(Part::Caudal, {10, 10}, {50, 40}, 0.0f, photo);
  fin.mesh.indices = {0, 1, 2, 0, 2, 3};  // one winding only: double-sided lighting must not depend on it
  r.setFinMeshes(std::span<const FinMesh>(&fin, 1));
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.textured = false;
  OrbitCamera cam;
  cam.perspective = false;
  cam.target = {30, 25, 0};
  cam.distance = 100.0f;
  std::array<int, 2> green{};
  for (int side = 0; side < 2; ++side) {
    cam.yawDegrees = side == 0 ? 0.0f : 180.0f;
    r.render(target, ViewParams::fromOrbit(cam), style);
    green[std::size_t(side)] = target.readRgba().at(32, 24)[1];
  }
  EXPECT_NE(green[0], int(std::lround(style.background.g * 255.0f)));
  EXPECT_EQ(green[0], green[1]);
}

TEST_F(ModelRendererTest, UploadsAreIncremental) {
  const glm::ivec2 photo(64, 48);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  Image tex(photo.x, photo.y, 4, 255);
  r.setBodyTexture(tex);
  EXPECT_EQ(r.textureUploads(), 1u);
  r.setBodyTexture(tex);
  EXPECT_EQ(r.textureUploads(), 1u) << "same pixels: no upload";
  tex.pixels[5] = 3;
  r.setBodyTexture(tex);
  EXPECT_EQ(r.textureUploads(), 2u);
  r.setFinTexture(1, tex);
  r.setFinTexture(1, tex);
  EXPECT_EQ(r.textureUploads(), 3u);
  r.setBodyTexture(Image());
  EXPECT_EQ(r.textureUploads(), 3u);
  EXPECT_THROW(r.setBodyTexture(Image(4, 4, 2)), Error);

  // A drag: same vertex and index counts -> overwritten in place, and the silhouette follows.
  r.setBodyMesh(boxMesh({10, 10, -5}, {20, 20, 5}, photo));
  EXPECT_EQ(r.bodyReallocations(), 1u);
  EXPECT_EQ(r.bodyVertexCount(), 24u);
  EXPECT_EQ(r.bodyTriangleCount(), 12u);
  r.updateBodyMesh(boxMesh({30, 10, -5}, {44, 20, 5}, photo));
  EXPECT_EQ(r.bodyReallocations(), 1u);
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.silhouette = true;
  r.render(target, ViewParams::photoFrame(), style);
  const Mask m = readSilhouette(target);
  EXPECT_EQ(m.area(), 140u);
  EXPECT_TRUE(m.at(30, photo.y - 11));
  EXPECT_FALSE(m.at(15, photo.y - 15));
  // Another topology reallocates.
  r.updateBodyMesh(
      tetrahedron({glm::vec3(1, 1, 0), glm::vec3(30, 1, 0), glm::vec3(1, 30, 0), glm::vec3(5, 5, 9)}, photo));
  EXPECT_EQ(r.bodyReallocations(), 2u);
  // An empty mesh draws nothing.
  r.setBodyMesh(MeshData());
  r.render(target, ViewParams::photoFrame(), style);
  EXPECT_EQ(readSilhouette(target).area(), 0u);
}

TEST_F(ModelRendererTest, RefusesBadMeshesAndTargets) {
  ModelRenderer r;
  r.setPhotoFrame({16, 16});
  MeshData bad = boxMesh({1, 1, -1}, {5, 5, 1}, {16, 16});
  bad.indices.push_back(0);
  EXPECT_THROW(r.setBodyMesh(bad), Error);
  bad = boxMesh({1, 1, -1}, {5, 5, 1}, {16, 16});
  bad.indices[4] = 999;
  try {
    r.setBodyMesh(bad);
    ADD_FAILURE() << "index out of range accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr);
  }
  bad = boxMesh({1, 1, -1}, {5, 5, 1}, {16, 16});
  bad.normals.pop_back();
  EXPECT_THROW(r.setBodyMesh(bad), Error);
  RenderTarget noDepth = RenderTarget::create({16, 16}, GL_RGBA8, 0);
  EXPECT_THROW(r.render(noDepth, ViewParams::photoFrame(), RenderStyle()), Error);
  RenderStyle sil;
  sil.silhouette = true;
  EXPECT_NO_THROW(r.render(noDepth, ViewParams::photoFrame(), sil)) << "a silhouette needs no depth";
  RenderTarget empty;
  EXPECT_THROW(r.render(empty, ViewParams::photoFrame(), sil), Error);
  ModelRenderer noFrame;
  RenderTarget t = RenderTarget::create({16, 16});
  EXPECT_THROW(noFrame.render(t, ViewParams::photoFrame(), sil), Error) << "no photo frame set";
}

TEST_F(ModelRendererTest, WireframeAndSectionCurvesOverlay) {
  const glm::ivec2 photo(96, 64);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  r.setBodyMesh(boxMesh({10, 10, -10}, {80, 50, 10}, photo));
  // Three section loops around the box (enclosing its cross-section), through pixel centres x = 30.5, 45.5, 60.5.
  std::vector<std::vector<glm::vec3>> curves;
  for (float x : {30.5f, 45.5f, 60.5f}) {
    std::vector<glm::vec3> c;
    for (int i = 0; i < 32; ++i) {
      const float a = 2.0f * 3.14159265f * float(i) / 32.0f;
      c.push_back({x, 30.0f + 28.8f * std::cos(a), 14.6f * std::sin(a)});  // encloses the box's section
    }
    curves.push_back(c);
  }
  r.setSectionCurves(curves);
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.textured = false;
  r.render(target, ViewParams::photoFrame(), style);
  EXPECT_EQ(countColor(target.readRgba(), style.sectionColor, 2), 0u);
  EXPECT_EQ(countColor(target.readRgba(), style.wireColor, 2), 0u);
  style.sectionCurves = true;
  style.highlightSection = 1;
  r.render(target, ViewParams::photoFrame(), style);
  const Image withCurves = target.readRgba();
  EXPECT_GT(countColor(withCurves, style.sectionColor, 2), 40u);
  EXPECT_GT(countColor(withCurves, style.highlightColor, 2), 20u);
  // The highlighted curve is the one at x = 45.5: column 45.
  EXPECT_EQ(withCurves.at(45, 5)[0], 255);
  EXPECT_EQ(withCurves.at(30, 5)[0], 255);
  EXPECT_NE(withCurves.at(30, 5)[1], withCurves.at(45, 5)[1]);
  style.sectionCurves = false;
  style.wireframe = true;
  r.render(target, ViewParams::photoFrame(), style);
  EXPECT_GT(countColor(target.readRgba(), style.wireColor, 2), 100u) << "box edges and diagonals";
}

TEST_F(ModelRendererTest, RestoresGlState) {
  const glm::ivec2 photo(32, 32);
  ModelRenderer r;
  r.setPhotoFrame(photo);
  r.setBodyMesh(boxMesh({4, 4, -4}, {20, 20, 4}, photo));
  const FinMesh fin = finQuad(Part::Dorsal, {20, 4}, {30, 20}, 0.0f, photo);
  r.setFinMeshes(std::span<const FinMesh>(&fin, 1));
  RenderTarget target = RenderTarget::create(photo);
  RenderTarget other = RenderTarget::create({8, 8});

  // Someone else's state: ImGui-like blend + scissor, odd depth/cull/polygon settings, a program and a VAO.
  VertexArray vao = VertexArray::create();
  Program prog = Program::fromSources("#version 450 core\nvoid main() { gl_Position = vec4(0.0); }\n", "v",
                                      "#version 450 core\nout vec4 o;\nvoid main() { o = vec4(1.0); }\n", "f");
  Texture2D tex = Texture2D::create(2, 2, GL_RGBA8);
  other.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
  glViewport(1, 2, 3, 4);
  glEnable(GL_BLEND);
  glEnable(GL_SCISSOR_TEST);
  glEnable(GL_CULL_FACE);
  glCullFace(GL_FRONT);
  glFrontFace(GL_CCW);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_FALSE);
  glColorMask(GL_TRUE, GL_FALSE, GL_TRUE, GL_FALSE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_POINT);
  glEnable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(3.0f, 4.0f);
  glActiveTexture(GL_TEXTURE3);
  glBindTextureUnit(0, tex.id());
  prog.use();
  vao.bind();

  for (bool sil : {false, true})
    for (bool overlays : {false, true}) {
      RenderStyle style;
      style.silhouette = sil;
      style.wireframe = overlays;
      style.sectionCurves = overlays;
      r.render(target, ViewParams::photoFrame(), style);
      GLint i = 0, v[4] = {};
      GLboolean b = 0, mask[4] = {};
      GLfloat f = 0;
      glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &i);
      EXPECT_EQ(GLuint(i), other.framebuffer().id());
      glGetIntegerv(GL_VIEWPORT, v);
      EXPECT_EQ(v[0], 1);
      EXPECT_EQ(v[3], 4);
      EXPECT_TRUE(glIsEnabled(GL_BLEND));
      EXPECT_TRUE(glIsEnabled(GL_SCISSOR_TEST));
      EXPECT_TRUE(glIsEnabled(GL_CULL_FACE));
      EXPECT_TRUE(glIsEnabled(GL_POLYGON_OFFSET_FILL));
      EXPECT_FALSE(glIsEnabled(GL_DEPTH_TEST));
      EXPECT_FALSE(glIsEnabled(GL_DEPTH_CLAMP));
      glGetIntegerv(GL_CULL_FACE_MODE, &i);
      EXPECT_EQ(i, GL_FRONT);
      glGetIntegerv(GL_FRONT_FACE, &i);
      EXPECT_EQ(i, GL_CCW);
      glGetIntegerv(GL_DEPTH_FUNC, &i);
      EXPECT_EQ(i, GL_GREATER);
      glGetBooleanv(GL_DEPTH_WRITEMASK, &b);
      EXPECT_EQ(b, GL_FALSE);
      glGetBooleanv(GL_COLOR_WRITEMASK, mask);
      EXPECT_EQ(mask[1], GL_FALSE);
      EXPECT_EQ(mask[2], GL_TRUE);
      glGetIntegerv(GL_POLYGON_MODE, v);
      EXPECT_EQ(v[0], GL_POINT);
      glGetFloatv(GL_POLYGON_OFFSET_UNITS, &f);
      EXPECT_EQ(f, 4.0f);
      glGetIntegerv(GL_ACTIVE_TEXTURE, &i);
      EXPECT_EQ(i, GL_TEXTURE3);
      glActiveTexture(GL_TEXTURE0);
      glGetIntegerv(GL_TEXTURE_BINDING_2D, &i);
      EXPECT_EQ(GLuint(i), tex.id());
      glActiveTexture(GL_TEXTURE3);
      glGetIntegerv(GL_CURRENT_PROGRAM, &i);
      EXPECT_EQ(GLuint(i), prog.id());
      glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &i);
      EXPECT_EQ(GLuint(i), vao.id());
    }
  // Leave the default state for the next cases.
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glDisable(GL_CULL_FACE);
  glCullFace(GL_BACK);
  glDepthFunc(GL_LESS);
  glDepthMask(GL_TRUE);
  glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  glDisable(GL_POLYGON_OFFSET_FILL);
  glPolygonOffset(0.0f, 0.0f);
  glActiveTexture(GL_TEXTURE0);
  glBindTextureUnit(0, 0);
  glUseProgram(0);
  glBindVertexArray(0);
}

}  // namespace
}  // namespace fish::gl::test
