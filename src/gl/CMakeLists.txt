# GL layer: geom + OpenGL 4.5 core (glvnd libOpenGL, no loader), EGL (headless) and GLFW (desktop).
# Must not see ImGui or OpenCV.
fish_embed_files(fish_shaders NAME fish::gl::embeddedShader FILES
  ${PROJECT_SOURCE_DIR}/shaders/canvas.vert
  ${PROJECT_SOURCE_DIR}/shaders/canvas.frag
  ${PROJECT_SOURCE_DIR}/shaders/model.vert
  ${PROJECT_SOURCE_DIR}/shaders/model.frag
  ${PROJECT_SOURCE_DIR}/shaders/silhouette.frag
  ${PROJECT_SOURCE_DIR}/shaders/lines.frag
  ${PROJECT_SOURCE_DIR}/shaders/silhouette2d.vert
  ${PROJECT_SOURCE_DIR}/shaders/silhouette2d.frag
  ${PROJECT_SOURCE_DIR}/shaders/silhouette_bits.vert
  ${PROJECT_SOURCE_DIR}/shaders/silhouette_bits.frag
  ${PROJECT_SOURCE_DIR}/shaders/xor_count.vert
  ${PROJECT_SOURCE_DIR}/shaders/xor_count.frag
  ${PROJECT_SOURCE_DIR}/shaders/xor_count.comp)

add_library(fish_gl STATIC
  egl_context.cpp
  glfw_window.cpp
  objects.cpp
  render_target.cpp
  shaders.cpp
  workarounds.cpp
  canvas_renderer.cpp
  camera.cpp
  model_renderer.cpp
  model_scene.cpp
  silhouette_evaluator.cpp)
target_include_directories(fish_gl PUBLIC ${PROJECT_SOURCE_DIR}/src)
# glfw is public: GlfwWindow::handle() hands out the GLFWwindow* (e.g. to ImGui's GLFW backend).
target_link_libraries(fish_gl
  PUBLIC fish_geom OpenGL::OpenGL glm::glm glfw
  PRIVATE fish_shaders OpenGL::EGL Threads::Threads fish_warnings)
