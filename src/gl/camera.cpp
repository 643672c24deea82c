#include "gl/camera.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include "geom/error.h"

namespace fish::gl {

namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ExitCode::Software, "camera: " + message); }

float clampPitch(float p) { return std::clamp(p, -90.0f, 90.0f); }

// Near and far distances (along the view direction, from the eye) that enclose `bounds` in view space, with a margin
// so faces lying exactly on the box are not clipped. Orthographic near may be negative (geometry behind the eye).
glm::vec2 depthRange(const glm::mat4& view, const Bounds3& bounds, bool perspective, float distance) {
  if (bounds.empty()) return perspective ? glm::vec2(distance * 1e-2f, distance * 1e2f) : glm::vec2(-1e4f, 1e4f);
  float dmin = INFINITY, dmax = -INFINITY;
  for (const glm::vec3& c : bounds.corners()) {
    const float d = -(view * glm::vec4(c, 1.0f)).z;
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
  }
  const float margin = 0.01f * (dmax - dmin) + 1.0f;
  float near = dmin - margin, far = dmax + margin;
  if (perspective) {
    // Geometry in front of the near plane is still drawn (depth clamp); keep near positive and the ratio sane.
    if (far <= 0.0f) return {distance * 1e-2f, distance * 1e2f};
    near = std::max({near, far * 1e-4f, 1e-3f});
  }
  return {near, far};
}

}  // namespace

void Bounds3::add(const glm::vec3& p) {
  if (empty()) {
    min = max = p;
    return;
  }
  min = glm::min(min, p);
  max = glm::max(max, p);
}

void Bounds3::add(const Bounds3& b) {
  if (b.empty()) return;
  add(b.min);
  add(b.max);
}

std::array<glm::vec3, 8> Bounds3::corners() const {
  std::array<glm::vec3, 8> c;
  for (int i = 0; i < 8; ++i)
    c[std::size_t(i)] = {(i & 1) ? max.x : min.x, (i & 2) ? max.y : min.y, (i & 4) ? max.z : min.z};
  return c;
}

glm::vec3 orbitBack(const OrbitCamera& c) {
  const float yaw = glm::radians(c.yawDegrees), pitch = glm::radians(clampPitch(c.pitchDegrees));
  return {std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch)};
}

glm::vec3 orbitRight(const OrbitCamera& c) {
  const float yaw = glm::radians(c.yawDegrees);
  return {std::cos(yaw), 0.0f, -std::sin(yaw)};
}

glm::vec3 orbitUp(const OrbitCamera& c) { return glm::cross(orbitBack(c), orbitRight(c)); }

CameraMatrices cameraMatrices(const ViewParams& v, glm::ivec2 outputSize, glm::ivec2 photoFrame,
                              const Bounds3& bounds) {
  if (outputSize.x <= 0 || outputSize.y <= 0)
    fail("output size " + std::to_string(outputSize.x) + "x" + std::to_string(outputSize.y) + " has no area");
  CameraMatrices m;
  if (v.kind == ViewParams::Kind::PhotoFrame) {
    if (photoFrame.x <= 0 || photoFrame.y <= 0)
      fail("photo frame " + std::to_string(photoFrame.x) + "x" + std::to_string(photoFrame.y) + " has no area");
    // Eye above everything on +z; glm::ortho(0, Pw, 0, Ph) maps world x, y straight to the frame, so the viewport
    // transform gives window x = x * W / Pw with no offset to round.
    const float zTop = bounds.empty() ? 0.0f : bounds.max.z;
    const float zBottom = bounds.empty() ? 0.0f : bounds.min.z;
    const float margin = 0.01f * (zTop - zBottom) + 1.0f;
    m.eye = {0.5f * float(photoFrame.x), 0.5f * float(photoFrame.y), zTop + margin};
    m.view = glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, -m.eye.z));
    m.projection =
        glm::ortho(0.0f, float(photoFrame.x), 0.0f, float(photoFrame.y), 0.0f, zTop - zBottom + 2.0f * margin);
    m.forward = {0.0f, 0.0f, -1.0f};
    m.perspective = false;
    return m;
  }
  const OrbitCamera& c = v.orbit;
  if (!(c.distance > 0.0f) || !std::isfinite(c.distance)) fail("orbit distance must be positive and finite");
  if (!(c.fovYDegrees > 0.0f && c.fovYDegrees < 180.0f)) fail("field of view must be in (0, 180) degrees");
  if (!std::isfinite(c.yawDegrees) || !std::isfinite(c.pitchDegrees) || !std::isfinite(c.target.x) ||
      !std::isfinite(c.target.y) || !std::isfinite(c.target.z))
    fail("orbit angles and target must be finite");
  const glm::vec3 back = orbitBack(c), right = orbitRight(c), up = glm::cross(back, right);
  m.eye = c.target + c.distance * back;
  m.forward = -back;
  m.perspective = c.perspective;
  // Rows right, up, back: the same matrix glm::lookAt builds, without its degenerate case at the poles.
  m.view = glm::mat4(1.0f);
  for (int i = 0; i < 3; ++i) {
    m.view[i][0] = right[i];
    m.view[i][1] = up[i];
    m.view[i][2] = back[i];
  }
  m.view[3] = glm::vec4(-glm::dot(right, m.eye), -glm::dot(up, m.eye), -glm::dot(back, m.eye), 1.0f);
  const float aspect = float(outputSize.x) / float(outputSize.y);
  const glm::vec2 range = depthRange(m.view, bounds, c.perspective, c.distance);
  const float fovY = glm::radians(c.fovYDegrees);
  if (c.perspective) {
    m.projection = glm::perspective(fovY, aspect, range.x, range.y);
  } else {
    const float halfH = c.distance * std::tan(0.5f * fovY), halfW = halfH * aspect;
    m.projection = glm::ortho(-halfW, halfW, -halfH, halfH, range.x, range.y);
  }
  return m;
}

glm::vec3 worldToPixel(const CameraMatrices& m, glm::ivec2 outputSize, const glm::vec3& world) {
  const glm::vec4 clip = m.projection * m.view * glm::vec4(world, 1.0f);
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  return {(ndc.x + 1.0f) * 0.5f * float(outputSize.x), (1.0f - ndc.y) * 0.5f * float(outputSize.y), ndc.z};
}

OrbitCamera presetCamera(ViewPreset preset, const Bounds3& bounds, const glm::vec3& snoutDirection, float aspect,
                         bool perspective) {
  OrbitCamera c;
  c.perspective = perspective;
  glm::vec3 dir = snoutDirection;
  if (!(glm::length(dir) > 1e-6f) || !std::isfinite(glm::length(dir))) dir = {1.0f, 0.0f, 0.0f};
  dir = glm::normalize(dir);
  switch (preset) {
    case ViewPreset::Side: break;
    case ViewPreset::Top: c.pitchDegrees = 90.0f; break;
    case ViewPreset::Front:
      c.yawDegrees = glm::degrees(std::atan2(dir.x, dir.z));
      c.pitchDegrees = glm::degrees(std::asin(std::clamp(dir.y, -1.0f, 1.0f)));
      break;
    case ViewPreset::ThreeQuarter:
      c.yawDegrees = dir.x >= 0.0f ? kThreeQuarterYawDegrees : -kThreeQuarterYawDegrees;
      c.pitchDegrees = kThreeQuarterPitchDegrees;
      break;
  }
  if (bounds.empty()) return c;
  if (!(aspect > 0.0f) || !std::isfinite(aspect)) aspect = 1.0f;
  c.target = bounds.center();
  const glm::vec3 back = orbitBack(c), right = orbitRight(c), up = glm::cross(back, right);
  const float tanY = std::tan(0.5f * glm::radians(c.fovYDegrees)), tanX = tanY * aspect;
  constexpr float kMargin = 1.05f;
  float needed = 0.0f;
  for (const glm::vec3& corner : bounds.corners()) {
    const glm::vec3 d = corner - c.target;
    const float x = std::abs(glm::dot(d, right)), y = std::abs(glm::dot(d, up)), z = glm::dot(d, back);
    // Orthographic: half-height needed. Perspective: eye distance needed so the corner is inside the frustum.
    needed = perspective ? std::max({needed, z + x / tanX, z + y / tanY}) : std::max({needed, y, x / aspect});
  }
  needed = std::max(needed, 1e-3f);
  c.distance = perspective ? needed * kMargin : needed * kMargin / tanY;
  return c;
}

OrbitCamera orbitBy(OrbitCamera c, float dYawDegrees, float dPitchDegrees) {
  c.yawDegrees = std::remainder(c.yawDegrees + dYawDegrees, 360.0f);
  c.pitchDegrees = clampPitch(c.pitchDegrees + dPitchDegrees);
  return c;
}

OrbitCamera panBy(OrbitCamera c, glm::vec2 pixels, float viewHeightPx) {
  if (!(viewHeightPx > 0.0f)) return c;
  const float worldPerPixel = 2.0f * c.distance * std::tan(0.5f * glm::radians(c.fovYDegrees)) / viewHeightPx;
  c.target += (-pixels.x * orbitRight(c) + pixels.y * orbitUp(c)) * worldPerPixel;
  return c;
}

OrbitCamera zoomBy(OrbitCamera c, float factor) {
  if (!(factor > 0.0f) || !std::isfinite(factor)) return c;
  c.distance = std::clamp(c.distance / factor, 1e-3f, 1e7f);
  return c;
}

}  // namespace fish::gl
