#pragma once
// Cameras of the 3D viewport as plain math (GLM only, no GL calls): the photo-frame side view, an orbit camera for
// the editor, the side/front/top/three-quarter presets, and the world -> output pixel mapping the renderer uses.
//
// World frame (geom/fish_model.h): x = photo x, y = photoHeight - photo y (up), z towards the side-view camera, all
// in photo pixels.
//
// Output pixels: origin at the top-left of the rendered image, x right, y down; pixel (c, r) covers
// [c, c+1) x [r, r+1) and is inside a triangle when its centre (c + 0.5, r + 0.5) is (GL's rasterization rule;
// which side an edge through a centre falls on is the driver's tie-break). The renderer stores the image top row
// first, so read-back row r is output row r.
//
// Photo-frame side view: output pixel (c, r) of a W x H render of an Pw x Ph photo frame shows world
// x = (c + 0.5) * Pw / W, y = Ph - (r + 0.5) * Ph / H, i.e. at photo size photo pixel (c, r) exactly. A box with
// world x in [10, 20], y in [5, 15] covers output columns 10..19 and rows Ph-15..Ph-6.
#include <array>

#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace fish::gl {

// Axis-aligned box in world units; empty when min > max on any axis.
struct Bounds3 {
  glm::vec3 min{1.0f};
  glm::vec3 max{-1.0f};
  bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
  void add(const glm::vec3& p);
  void add(const Bounds3& b);
  glm::vec3 center() const { return 0.5f * (min + max); }
  glm::vec3 extent() const { return max - min; }
  std::array<glm::vec3, 8> corners() const;
};

// Orbit camera: looks at `target` from `distance` world units away. Angles in degrees:
//  - yaw about world +y; 0 = camera on +z looking along -z (the side view), 90 = camera on +x looking along -x;
//  - pitch = elevation; +90 = camera above, looking straight down (-y), with world -z at the top of the picture.
// Screen right = (cos yaw, 0, -sin yaw); screen up = back x right, where back (target -> eye) =
// (sin yaw cos pitch, sin pitch, cos yaw cos pitch). Pitch is clamped to [-90, 90]; no singularity at the poles.
// Perspective: vertical field of view fovYDegrees. Orthographic: the visible height is 2 distance tan(fovY / 2), the
// same as the perspective frustum's height at the target, so zooming (changing distance) works in both modes.
struct OrbitCamera {
  float yawDegrees = 0.0f;
  float pitchDegrees = 0.0f;
  float distance = 1000.0f;  // > 0
  glm::vec3 target{0.0f};
  bool perspective = true;
  float fovYDegrees = 30.0f;  // (0, 180)
  bool operator==(const OrbitCamera&) const = default;
};

struct ViewParams {
  enum class Kind {
    PhotoFrame,  // the side view in the photo frame: orthographic x in [0, Pw], y in [0, Ph], looking along -z,
                 // stretched to the target's size (non-uniform when its aspect differs from the photo's)
    Orbit,       // `orbit`, with the target's aspect ratio
  };
  Kind kind = Kind::PhotoFrame;
  OrbitCamera orbit;
  bool operator==(const ViewParams&) const = default;

  static ViewParams photoFrame() { return {}; }
  static ViewParams fromOrbit(const OrbitCamera& c) { return {Kind::Orbit, c}; }
};

enum class ViewPreset { Side, Front, Top, ThreeQuarter };
inline constexpr float kThreeQuarterYawDegrees = 40.0f;    // towards the snout (mirrored for a fish facing left)
inline constexpr float kThreeQuarterPitchDegrees = 25.0f;  // from above

// Matrices of one view for a given output size, with near/far fitted around `bounds` (any geometry outside is still
// drawn: the renderer enables depth clamping). GL conventions: view space looks along -z, clip y up; the renderer
// flips y on top of `projection` to store the top row first.
struct CameraMatrices {
  glm::mat4 view{1.0f};
  glm::mat4 projection{1.0f};
  glm::vec3 eye{0.0f};       // world; for orthographic views a point on the view axis behind all of `bounds`
  glm::vec3 forward{0.0f, 0.0f, -1.0f};  // unit, world direction the camera looks along
  bool perspective = false;
};
// Throws fish::Error(Software) for a size without area, a non-positive or non-finite distance, a field of view
// outside (0, 180), or (PhotoFrame) a photo frame without area.
CameraMatrices cameraMatrices(const ViewParams& view, glm::ivec2 outputSize, glm::ivec2 photoFrame,
                              const Bounds3& bounds);

// Output pixel position (continuous, origin top-left, y down; see above) and NDC depth of a world point.
glm::vec3 worldToPixel(const CameraMatrices& m, glm::ivec2 outputSize, const glm::vec3& world);

// Unit vectors of an orbit camera (see OrbitCamera).
glm::vec3 orbitBack(const OrbitCamera& c);   // target -> eye
glm::vec3 orbitRight(const OrbitCamera& c);
glm::vec3 orbitUp(const OrbitCamera& c);

// A preset camera looking at all of `bounds`, filling an output of aspect ratio `aspect` (width / height) with a
// small margin. snoutDirection: unit world vector from the tail to the snout; Front looks from the snout along it,
// ThreeQuarter turns kThreeQuarterYawDegrees towards the snout side (negative yaw when the snout points to -x).
OrbitCamera presetCamera(ViewPreset preset, const Bounds3& bounds, const glm::vec3& snoutDirection, float aspect,
                         bool perspective);

// Editor interaction on an orbit camera (pure functions; the editor maps mouse motion to these).
OrbitCamera orbitBy(OrbitCamera c, float dYawDegrees, float dPitchDegrees);  // pitch clamped to [-90, 90]
// Moves the target so the scene follows a mouse drag of `pixels` (x right, y down) in an output `viewHeightPx` high.
OrbitCamera panBy(OrbitCamera c, glm::vec2 pixels, float viewHeightPx);
// distance /= factor (factor > 1 zooms in); distance kept within [1e-3, 1e7].
OrbitCamera zoomBy(OrbitCamera c, float factor);

}  // namespace fish::gl
