#version 450 core
// A batch of 2D silhouettes (target pixels, see gl/silhouette_evaluator.h) in one draw: every vertex carries the
// index k of its silhouette, and the fragment shader sets bit k. Frame pixel = target pixel - u_origin; clip y =
// 2 * pixel.y / H - 1, so GL row r holds frame row r (no flip anywhere).

layout(location = 0) in vec2 a_position;
layout(location = 1) in uint a_bit;

uniform vec2 u_origin;  // target pixel of frame pixel (0, 0)
uniform vec2 u_size;    // framebuffer size in pixels

flat out uint v_bit;

void main() {
  v_bit = a_bit;
  gl_Position = vec4((a_position - u_origin) / u_size * 2.0 - 1.0, 0.0, 1.0);
}
