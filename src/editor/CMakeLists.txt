# Editor. Two targets so the layering is checked by the linker:
# - fish_editor_model: Document, commands, undo history, the GrabCut job runner, the blend stage's data (model
#   catalog, weights, fit target). geom + seg + io, no GL, no ImGui (pure tests link only this).
# - fish_editor: the ImGui shell on top (panels, canvas, EditorApp, runEditor, the fit job's GL thread) + fish_gl.
add_library(fish_editor_model STATIC
  autosave_controller.cpp
  persistence.cpp
  commands.cpp
  document.cpp
  blend_model.cpp
  segmentation_job.cpp)
target_include_directories(fish_editor_model PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fish_editor_model
  PUBLIC fish_geom Threads::Threads
  PRIVATE fish_seg fish_io fish_warnings)

add_library(fish_editor STATIC
  view_math.cpp
  panel.cpp
  path_dialog.cpp
  panels.cpp
  canvas_panel.cpp
  model_panels.cpp
  fit_job.cpp
  blend_panels.cpp
  editor_app.cpp
  editor_main.cpp)
target_link_libraries(fish_editor
  PUBLIC fish_editor_model fish_gl fish_geom PkgConfig::IMGUI
  PRIVATE fish_seg fish_io glfw OpenGL::OpenGL Threads::Threads fish_warnings)
