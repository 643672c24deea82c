#version 450 core
// Binary coverage into an R8 target: 1.0 (255) where a triangle covers the pixel centre; the clear value is 0.

layout(location = 0) out vec4 o_color;

void main() { o_color = vec4(1.0); }
