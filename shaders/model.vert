#version 450 core
// Body and fin meshes (and the section-curve lines) in world space: x right, y up, z towards the side-view camera,
// photo pixels. Texture coordinates have (0, 0) at the photo's top-left (texture row 0 = photo row 0).
// u_viewProjection includes the y flip that stores the picture top row first (see model_renderer.cpp).

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;  // unit; absent (0) for lines
layout(location = 2) in vec2 a_uv;      // absent (0) for lines

uniform mat4 u_viewProjection;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;

void main() {
  v_world = a_position;
  v_normal = a_normal;
  v_uv = a_uv;
  gl_Position = u_viewProjection * vec4(a_position, 1.0);
}
