#version 450 core
// Binary coverage: 1.0 in every channel where the model covers the pixel centre (the clear colour is 0). Fins are
// cut by their mask: the alpha of the nearest level-0 texel (texelFetch, no filtering), so a side view at photo
// size tests exactly the photo pixel under each pixel centre.

layout(binding = 0) uniform sampler2D u_texture;  // RGBA8

uniform bool u_alphaTest;

in vec2 v_uv;

layout(location = 0) out vec4 o_color;

void main() {
  if (u_alphaTest) {
    ivec2 size = textureSize(u_texture, 0);
    ivec2 texel = clamp(ivec2(floor(v_uv * vec2(size))), ivec2(0), size - 1);
    if (texelFetch(u_texture, texel, 0).a < 0.5) discard;
  }
  o_color = vec4(1.0);
}
