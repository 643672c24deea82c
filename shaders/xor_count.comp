#version 450 core
// XOR pixel count of the rendered silhouette against the target over a region: each invocation tests a 4 x 1 run
// of pixels, a work group sums into shared memory, and one atomicAdd per non-zero group goes to the SSBO (fewer
// global atomics than one per pixel; llvmpipe runs a work group on one thread, so shared atomics are cheap).

layout(local_size_x = 16, local_size_y = 16) in;

layout(binding = 0) uniform sampler2D u_target;      // R8, 1.0 inside
layout(binding = 1) uniform sampler2D u_silhouette;  // R8, 1.0 inside

layout(std430, binding = 0) buffer Count { uint u_count; };

uniform ivec4 u_region;  // x0, y0, x1, y1 (texels, end exclusive)

shared uint s_sum;

void main() {
  if (gl_LocalInvocationIndex == 0u) s_sum = 0u;
  barrier();
  ivec2 base = u_region.xy + ivec2(gl_GlobalInvocationID.x * 4u, gl_GlobalInvocationID.y);
  uint n = 0u;
  if (base.y < u_region.w) {
    for (int i = 0; i < 4; ++i) {
      ivec2 p = base + ivec2(i, 0);
      if (p.x < u_region.z) {
        bool t = texelFetch(u_target, p, 0).r > 0.5;
        bool s = texelFetch(u_silhouette, p, 0).r > 0.5;
        n += uint(t != s);
      }
    }
  }
  if (n != 0u) atomicAdd(s_sum, n);
  barrier();
  if (gl_LocalInvocationIndex == 0u && s_sum != 0u) atomicAdd(u_count, s_sum);
}
