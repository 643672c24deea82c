# GL layer tests. Those with a context create a headless EGL one (no display needed); all carry the label "gl".
fish_add_gtest(gl_shaders_test SOURCES shaders_test.cpp LIBS fish_gl LABELS gl)
fish_add_gtest(gl_context_test SOURCES context_test.cpp LIBS fish_gl LABELS gl)
# The same cases once more with eglTerminate back on (src/gl/workarounds.cpp keeps it off by default), so the
# display's user count is still exercised: destroying one context must not terminate the display under another.
add_test(NAME gl_context_test.egl_terminate COMMAND gl_context_test)
set_tests_properties(gl_context_test.egl_terminate PROPERTIES LABELS gl
  ENVIRONMENT "FISHMODEL_GL_DISABLE_WORKAROUNDS=mesa-egl-terminate-leaks")
fish_add_gtest(gl_objects_test SOURCES objects_test.cpp LIBS fish_gl LABELS gl)
fish_add_gtest(gl_canvas_renderer_test SOURCES canvas_renderer_test.cpp LIBS fish_gl LABELS gl)

# Prints the headless context's renderer and version (for logs and the README); not a test.
add_executable(gl_info gl_info.cpp)
target_link_libraries(gl_info PRIVATE fish_gl fish_warnings)

# The embedding step itself (cmake/embed_files_run.cmake) on awkward bytes: quotes, backslashes, a tab, CRLF,
# UTF-8, no final newline, and an empty file.
fish_embed_files(gl_embed_test_files NAME fish::gl::test::embeddedTestFile FILES
  ${CMAKE_CURRENT_SOURCE_DIR}/embed_data/tricky.txt
  ${CMAKE_CURRENT_SOURCE_DIR}/embed_data/empty.txt)
fish_add_gtest(gl_embed_files_test SOURCES embed_files_test.cpp LIBS gl_embed_test_files LABELS gl)

# The 3D model renderer: camera math (no context), then silhouettes against a CPU rasterizer, the photo-frame pixel
# mapping, shading, uploads and state restoration on synthetic meshes.
fish_add_gtest(gl_camera_test SOURCES camera_test.cpp LIBS fish_gl LABELS gl)
fish_add_gtest(gl_model_renderer_test SOURCES model_renderer_test.cpp LIBS fish_gl LABELS gl)
# Golden images of the textured sample model (tests/gl/golden/*.png; FISH_UPDATE_GOLDEN=1 rewrites them, see the
# source). Builds the sample model through segmentation and geom, hence fish_seg and fish_io.
fish_add_gtest(gl_model_golden_test SOURCES model_golden_test.cpp LIBS fish_gl fish_seg fish_io LABELS gl)

# Render timings of the sample model (prints; asserts nothing).
add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE fish_gl fish_seg benchmark::benchmark fish_warnings)
target_compile_definitions(render_bench PRIVATE FISH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The fit's silhouette evaluator: the GPU XOR count against a CPU rasterizer (stated boundary-pixel budget), the
# three counting paths against each other, placement, bad input, state restoration.
fish_add_gtest(gl_silhouette_evaluator_test SOURCES silhouette_evaluator_test.cpp LIBS fish_gl LABELS gl)

# Weight fitting in the paper's setting (11 models, 341x213, 315 iterations) and the per-path E cost (prints only).
add_executable(fit_bench fit_bench.cpp)
target_link_libraries(fit_bench PRIVATE fish_gl fish_seg benchmark::benchmark fish_warnings)
target_include_directories(fit_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(fit_bench PRIVATE FISH_DATA_DIR="${FISH_DATA_DIR}")

# The blend fit on fish it has never seen: leave-one-out on the shared fish (both methods, photo size and 341x213),
# a 100-model database and the paper's setting (prints figures only; the thresholds are asserted by
# tests/app/fit_loo_test.cpp).
add_executable(fit_loo_bench fit_loo_bench.cpp)
target_link_libraries(fit_loo_bench PRIVATE fish_gl fish_seg fish_io fish_warnings)
target_include_directories(fit_loo_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(fit_loo_bench PRIVATE FISH_DATA_DIR="${FISH_DATA_DIR}")
