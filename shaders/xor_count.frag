#version 450 core
// XOR of the rendered silhouette and the target, one fragment per pixel of the region: a fragment survives (and is
// counted by the GL_SAMPLES_PASSED query around the draw) only where exactly one of them is inside. Drawn into a
// framebuffer without attachments, so the silhouette texture is sampled without a feedback loop.

layout(binding = 0) uniform sampler2D u_target;      // R8, 1.0 inside
layout(binding = 1) uniform sampler2D u_silhouette;  // R8, 1.0 inside

void main() {
  ivec2 p = ivec2(gl_FragCoord.xy);
  bool t = texelFetch(u_target, p, 0).r > 0.5;
  bool s = texelFetch(u_silhouette, p, 0).r > 0.5;
  if (t == s) discard;
}
