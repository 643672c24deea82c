// Camera math (gl/camera.h) without a GL context: the photo-frame pixel mapping, orbit frames, preset fits and the
// editor's orbit/pan/zoom.
#include <gtest/gtest.h>

#include <cmath>

#include <glm/geometric.hpp>

#include "geom/error.h"
#include "gl/camera.h"

namespace fish::gl::test {
namespace {

void expectNear(const glm::vec3& a, const glm::vec3& b, float tol, const char* what) {
  EXPECT_NEAR(a.x, b.x, tol) << what;
  EXPECT_NEAR(a.y, b.y, tol) << what;
  EXPECT_NEAR(a.z, b.z, tol) << what;
}

Bounds3 box(glm::vec3 lo, glm::vec3 hi) {
  Bounds3 b;
  b.add(lo);
  b.add(hi);
  return b;
}

TEST(Camera, PhotoFrameMapsWorldToPhotoPixels) {
  const glm::ivec2 photo(566, 256);
  const Bounds3 b = box({0, 0, -60}, {566, 256, 60});
  const CameraMatrices m = cameraMatrices(ViewParams::photoFrame(), photo, photo, b);
  EXPECT_FALSE(m.perspective);
  // World (x, y) -> pixel (x, H - y): photo pixel (c, r) has its centre at world (c + 0.5, H - r - 0.5).
  for (const glm::vec3 w :
       {glm::vec3(0, 0, 0), glm::vec3(10, 5, 30), glm::vec3(565.5f, 255.5f, -60), glm::vec3(283, 128, 60)}) {
    const glm::vec3 p = worldToPixel(m, photo, w);
    EXPECT_NEAR(p.x, w.x, 1e-3f);
    EXPECT_NEAR(p.y, float(photo.y) - w.y, 1e-3f);
    EXPECT_GT(p.z, -1.0f) << "inside the depth range";
    EXPECT_LT(p.z, 1.0f);
  }
  // Nearer to the camera (larger z) is smaller depth.
  EXPECT_LT(worldToPixel(m, photo, {5, 5, 50}).z, worldToPixel(m, photo, {5, 5, -50}).z);
  // --size 2x: scaled, non-uniform allowed.
  const glm::ivec2 out(1132, 128);
  const glm::vec3 p = worldToPixel(cameraMatrices(ViewParams::photoFrame(), out, photo, b), out, {10, 56, 0});
  EXPECT_NEAR(p.x, 20.0f, 1e-3f);
  EXPECT_NEAR(p.y, 100.0f, 1e-3f);
}

TEST(Camera, RefusesDegenerateInput) {
  const Bounds3 b = box({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(cameraMatrices(ViewParams::photoFrame(), {0, 10}, {10, 10}, b), Error);
  EXPECT_THROW(cameraMatrices(ViewParams::photoFrame(), {10, 10}, {0, 0}, b), Error);
  OrbitCamera c;
  c.distance = 0.0f;
  EXPECT_THROW(cameraMatrices(ViewParams::fromOrbit(c), {10, 10}, {}, b), Error);
  c.distance = 10.0f;
  c.fovYDegrees = 180.0f;
  EXPECT_THROW(cameraMatrices(ViewParams::fromOrbit(c), {10, 10}, {}, b), Error);
  c.fovYDegrees = 30.0f;
  c.yawDegrees = NAN;
  EXPECT_THROW(cameraMatrices(ViewParams::fromOrbit(c), {10, 10}, {}, b), Error);
}

TEST(Camera, OrbitFrameIsRightHandedAndPolesAreFine) {
  for (float yaw : {-170.0f, -90.0f, 0.0f, 35.0f, 90.0f, 180.0f})
    for (float pitch : {-90.0f, -45.0f, 0.0f, 25.0f, 90.0f}) {
      OrbitCamera c;
      c.yawDegrees = yaw;
      c.pitchDegrees = pitch;
      const glm::vec3 r = orbitRight(c), u = orbitUp(c), b = orbitBack(c);
      EXPECT_NEAR(glm::length(r), 1.0f, 1e-5f);
      EXPECT_NEAR(glm::length(u), 1.0f, 1e-5f);
      EXPECT_NEAR(glm::dot(r, u), 0.0f, 1e-5f);
      expectNear(glm::cross(r, u), b, 1e-5f, "right x up = back");
    }
  OrbitCamera side;
  expectNear(orbitBack(side), {0, 0, 1}, 1e-6f, "yaw 0: camera on +z");
  OrbitCamera top;
  top.pitchDegrees = 90.0f;
  expectNear(orbitBack(top), {0, 1, 0}, 1e-6f, "pitch 90: camera above");
  expectNear(orbitUp(top), {0, 0, -1}, 1e-6f, "top view: far side (-z) at the top");
  OrbitCamera front;
  front.yawDegrees = 90.0f;
  expectNear(orbitBack(front), {1, 0, 0}, 1e-6f, "yaw 90: camera on +x");
}

TEST(Camera, OrbitViewPutsTargetAtTheCentre) {
  OrbitCamera c;
  c.target = {100, 50, 0};
  c.distance = 500.0f;
  c.yawDegrees = 30.0f;
  c.pitchDegrees = 20.0f;
  const Bounds3 b = box({0, 0, -30}, {200, 100, 30});
  for (bool persp : {true, false}) {
    c.perspective = persp;
    const glm::ivec2 size(320, 200);
    const CameraMatrices m = cameraMatrices(ViewParams::fromOrbit(c), size, {}, b);
    const glm::vec3 p = worldToPixel(m, size, c.target);
    EXPECT_NEAR(p.x, 160.0f, 1e-3f);
    EXPECT_NEAR(p.y, 100.0f, 1e-3f);
    // Screen up is up: a point above the target lands above the centre (smaller row).
    EXPECT_LT(worldToPixel(m, size, c.target + orbitUp(c) * 10.0f).y, 100.0f);
    EXPECT_GT(worldToPixel(m, size, c.target + orbitRight(c) * 10.0f).x, 160.0f);
    for (const glm::vec3& corner : b.corners()) {
      const float z = worldToPixel(m, size, corner).z;
      EXPECT_GT(z, -1.0f);
      EXPECT_LT(z, 1.0f);
    }
  }
}

TEST(Camera, PresetsFitTheBoundsInsideTheOutput) {
  const Bounds3 b = box({40, 20, -25}, {520, 230, 25});
  for (ViewPreset preset : {ViewPreset::Side, ViewPreset::Front, ViewPreset::Top, ViewPreset::ThreeQuarter})
    for (bool persp : {false, true})
      for (glm::ivec2 size : {glm::ivec2(566, 256), glm::ivec2(200, 300)}) {
        const float aspect = float(size.x) / float(size.y);
        const OrbitCamera c = presetCamera(preset, b, {1, 0, 0}, aspect, persp);
        const CameraMatrices m = cameraMatrices(ViewParams::fromOrbit(c), size, {}, b);
        float minX = 1e9f, maxX = -1e9f, minY = 1e9f, maxY = -1e9f;
        for (const glm::vec3& corner : b.corners()) {
          const glm::vec3 p = worldToPixel(m, size, corner);
          minX = std::min(minX, p.x), maxX = std::max(maxX, p.x);
          minY = std::min(minY, p.y), maxY = std::max(maxY, p.y);
        }
        SCOPED_TRACE(testing::Message() << "preset " << int(preset) << " persp " << persp << " " << size.x);
        EXPECT_GE(minX, -0.01f);
        EXPECT_LE(maxX, float(size.x) + 0.01f);
        EXPECT_GE(minY, -0.01f);
        EXPECT_LE(maxY, float(size.y) + 0.01f);
        // Tight: the box fills most of the output in its tighter direction (perspective: the nearest corner decides,
        // so the projected box is not centred and fills less).
        EXPECT_GT(std::max((maxX - minX) / float(size.x), (maxY - minY) / float(size.y)), persp ? 0.75f : 0.9f);
      }
  // Front looks from the snout along the axis; a fish facing left is seen from -x.
  expectNear(orbitBack(presetCamera(ViewPreset::Front, b, {1, 0, 0}, 1.0f, false)), {1, 0, 0}, 1e-5f, "front");
  expectNear(orbitBack(presetCamera(ViewPreset::Front, b, {-1, 0, 0}, 1.0f, false)), {-1, 0, 0}, 1e-5f, "front left");
  EXPECT_GT(presetCamera(ViewPreset::ThreeQuarter, b, {1, 0, 0}, 1.0f, true).yawDegrees, 0.0f);
  EXPECT_LT(presetCamera(ViewPreset::ThreeQuarter, b, {-1, 0, 0}, 1.0f, true).yawDegrees, 0.0f);
}

TEST(Camera, OrbitPanZoom) {
  OrbitCamera c;
  c.distance = 100.0f;
  c.fovYDegrees = 90.0f;  // visible height 200 world units
  const OrbitCamera o = orbitBy(c, 370.0f, 120.0f);
  EXPECT_NEAR(o.yawDegrees, 10.0f, 1e-4f);
  EXPECT_EQ(o.pitchDegrees, 90.0f);
  // Dragging 100 px right in a 200 px high view moves the scene 100 world units right: the target goes left.
  const OrbitCamera p = panBy(c, {100.0f, -50.0f}, 200.0f);
  expectNear(p.target, {-100.0f, -50.0f, 0.0f}, 1e-3f, "pan");
  EXPECT_FLOAT_EQ(zoomBy(c, 2.0f).distance, 50.0f);
  EXPECT_FLOAT_EQ(zoomBy(c, 0.0f).distance, 100.0f) << "a bad factor leaves the camera alone";
}

}  // namespace
}  // namespace fish::gl::test
