#version 450 core
// One flat colour: wireframe edges and section curves.

uniform vec3 u_color;  // 0..1

layout(location = 0) out vec4 o_color;

void main() { o_color = vec4(u_color, 1.0); }
