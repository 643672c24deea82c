#version 450 core
// Full-screen triangle without vertex data (draw 3 vertices with an empty vertex array): covers the viewport,
// and the fragment shader does all the mapping from gl_FragCoord.

void main() {
  const vec2 corners[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  gl_Position = vec4(corners[gl_VertexID], 0.0, 1.0);
}
