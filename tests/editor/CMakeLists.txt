# Editor tests.
# - editor_document_test: Document, commands, undo/redo, history bound, the GrabCut job runner. No GL, no ImGui.
# - editor_headless_test (label gl): whole ImGui frames of EditorApp on a headless EGL context with synthetic mouse
#   and keyboard input.
# - editor_window_test (label window): the real `fishmodel` binary in a window under Xvfb, driven by xdotool and
#   checked by screenshots taken with system tools. It starts its own Xvfb (a free display via -displayfd).
# One label each: fish_add_gtest passes LABELS through gtest_discover_tests' PROPERTIES, where a second label would
# be read as a property name.
fish_add_gtest(editor_document_test SOURCES document_test.cpp
  LIBS fish_editor_model fish_seg fish_io opencv_core opencv_imgproc opencv_imgcodecs LABELS editor)
fish_add_gtest(editor_autosave_controller_test SOURCES autosave_controller_test.cpp
  LIBS fish_editor_model fish_seg fish_io LABELS editor)
fish_add_gtest(editor_headless_test SOURCES headless_test.cpp LIBS fish_editor fish_seg fish_io fish_gl LABELS gl)

if(TARGET fishmodel)
  fish_add_gtest(editor_window_test SOURCES window_test.cpp LIBS fish_io fish_seg LABELS window)
  target_compile_definitions(editor_window_test PRIVATE FISHMODEL_EXE="$<TARGET_FILE:fishmodel>")
  add_dependencies(editor_window_test fishmodel)
endif()

# Editor frame timings (Google Benchmark; prints, asserts nothing): build-ed/tests/editor/editor_bench
add_executable(editor_bench editor_bench.cpp)
target_link_libraries(editor_bench PRIVATE fish_editor fish_seg fish_io fish_gl benchmark::benchmark fish_warnings)
target_compile_definitions(editor_bench PRIVATE FISH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The blend stage: its non-GL data (catalog, weights, Document::setModel, fit target) and headless frames of the
# stage's panels (thumbnails, blending, Apply/undo, the fit on its worker thread).
fish_add_gtest(editor_blend_document_test SOURCES blend_document_test.cpp LIBS fish_editor_model fish_io fish_geom
               LABELS editor)
fish_add_gtest(blend_stage_test SOURCES blend_stage_test.cpp LIBS fish_editor fish_seg fish_io fish_gl LABELS gl)
# Crash recovery through EditorApp: autosave in a forked child, SIGKILL, the next start offers it (label gl).
fish_add_gtest(editor_recovery_test SOURCES recovery_test.cpp LIBS fish_editor fish_seg fish_io fish_gl LABELS gl)
