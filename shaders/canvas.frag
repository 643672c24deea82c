#version 450 core
// Segmentation canvas: photo, part masks tinted in each part's colour, the current part's stroke labels.
// Frames: "canvas" pixels have their origin at the canvas' top-left, y down, and the canvas is stored top row
// first, i.e. canvas row y is framebuffer row y (gl_FragCoord.y counts from framebuffer row 0). Photo pixels:
// origin top-left, y down, texture row y = photo row y. canvas = photo * u_zoom + u_offset.
// Keep the blend in step with fish::gl::canvasBlend (canvas_renderer.cpp), its CPU oracle.

layout(binding = 0) uniform sampler2D u_photo;   // RGB8, photo size
layout(binding = 1) uniform usampler2D u_owner;  // R8UI: 0 = no part, 1 + part index
layout(binding = 2) uniform usampler2D u_label;  // R8UI: 0 unmarked, 1 foreground, 2 background

uniform ivec2 u_photoSize;      // photo pixels; (0, 0) when there is no photo
uniform vec2 u_offset;          // canvas pixels
uniform float u_zoom;           // canvas pixels per photo pixel, > 0
uniform vec3 u_background;      // outside the photo, 0..1
uniform bool u_showMasks;
uniform bool u_showStrokes;
uniform float u_maskOpacity;    // 0..1
uniform float u_strokeOpacity;  // 0..1
uniform vec3 u_partColors[7];   // 0..1, indexed by part index

layout(location = 0) out vec4 o_color;

// x + (y - x) * a: the same expression as canvasBlend's on the CPU. `precise` keeps the compiler from fusing it
// into an fma, which would round differently from the CPU oracle.
vec3 blend(vec3 x, vec3 y, float a) {
  precise vec3 result = x + (y - x) * a;
  return result;
}

void main() {
  // gl_FragCoord.xy is the pixel centre (x + 0.5, y + 0.5); nearest photo texel = floor of the mapped centre.
  vec2 photoPos = (gl_FragCoord.xy - u_offset) / u_zoom;
  ivec2 texel = ivec2(floor(photoPos));
  if (any(lessThan(texel, ivec2(0))) || any(greaterThanEqual(texel, u_photoSize))) {
    o_color = vec4(u_background, 1.0);
    return;
  }
  vec3 color = texelFetch(u_photo, texel, 0).rgb;
  uint owner = texelFetch(u_owner, texel, 0).r;
  if (u_showMasks && owner > 0u && owner <= 7u) color = blend(color, u_partColors[owner - 1u], u_maskOpacity);
  uint label = texelFetch(u_label, texel, 0).r;
  if (u_showStrokes) {
    if (label == 1u) color = blend(color, vec3(1.0, 0.0, 0.0), u_strokeOpacity);
    else if (label == 2u) color = blend(color, vec3(0.0, 0.0, 1.0), u_strokeOpacity);
  }
  o_color = vec4(color, 1.0);
}
