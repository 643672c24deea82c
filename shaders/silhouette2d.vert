#version 450 core
// 2D silhouette triangles in target pixels, shifted to frame pixels: pixel = u_map.xy * p + u_map.zw (x right, y down,
// pixel edges, see gl/silhouette_evaluator.h). Clip y = 2 * pixel.y / H - 1, so GL row r holds mask row r and a
// read-back starts with the mask's top row (no flip anywhere).

layout(location = 0) in vec2 a_position;

uniform vec4 u_map;   // scale.xy, offset.xy
uniform vec2 u_size;  // framebuffer size in pixels

void main() {
  vec2 pixel = a_position * u_map.xy + u_map.zw;
  gl_Position = vec4(pixel / u_size * 2.0 - 1.0, 0.0, 1.0);
}
