#version 450 core
// Textured shading: Lambert diffuse + Blinn-Phong specular from one directional light, plus ambient, all in world
// space. Fins are alpha-tested (alpha < 0.5 discarded) and lit on the side that faces the viewer.
//
// Kept cheap for llvmpipe, where this shader is most of an editor frame (render_bench):
//  - the viewer is at infinity along the view direction (fixed-function GL's default, LIGHT_MODEL_LOCAL_VIEWER
//    false), so no per-fragment eye vector: exact for the orthographic views, a slightly wider highlight in
//    perspective; it halved the frame time at 1280x800;
//  - the specular power is Schlick's rational approximation x / (n - n x + x) of x^n instead of pow();
//  - the texture is fetched unconditionally (a fetch under a non-uniform-looking branch costs more in gallivm).
// Keep in step with shadeFlat() in tests/gl/model_renderer_test.cpp, its CPU oracle.

layout(binding = 0) uniform sampler2D u_texture;  // RGBA8, straight alpha, colours filled under transparent texels

uniform bool u_textured;     // false: u_albedo (the texture's alpha still cuts fins)
uniform vec3 u_albedo;       // 0..1
uniform bool u_alphaTest;
uniform bool u_doubleSided;  // a back face is lit with the normal flipped
uniform vec3 u_lightDir;     // world, unit, towards the light
uniform vec3 u_lightColor;
uniform vec3 u_ambient;
uniform float u_specular;
uniform float u_shininess;   // >= 1
uniform vec3 u_toViewer;     // world, unit: minus the view direction

in vec3 v_normal;
in vec2 v_uv;

layout(location = 0) out vec4 o_color;

void main() {
  vec4 texel = texture(u_texture, v_uv);
  if (u_alphaTest && texel.a < 0.5) discard;
  vec3 base = u_textured ? texel.rgb : u_albedo;
  float len = length(v_normal);
  vec3 n = len > 1e-8 ? v_normal / len : u_toViewer;  // a degenerate normal faces the viewer rather than giving NaN
  // Front faces are counter-clockwise seen from outside with the normal pointing there (geom/mesh.h), so the back
  // side of a fin is the flipped normal.
  if (u_doubleSided && !gl_FrontFacing) n = -n;
  float diffuse = max(dot(n, u_lightDir), 0.0);
  float x = max(dot(n, normalize(u_lightDir + u_toViewer)), 0.0);
  float spec = diffuse > 0.0 ? x / (u_shininess - u_shininess * x + x) : 0.0;
  vec3 color = base * (u_ambient + u_lightColor * diffuse) + u_specular * u_lightColor * spec;
  o_color = vec4(min(color, vec3(1.0)), 1.0);
}
