# Plain math and data: std, GLM, OpenMesh only.
add_library(fish_geom STATIC
  image.cpp
  part.cpp
  strokes.cpp
  contour.cpp
  project.cpp
  spline.cpp
  mesh.cpp
  fish_model.cpp
  model_builder.cpp
  om_mesh.cpp
  body_surface.cpp
  loft.cpp
  fin_mesh.cpp
  eye_mesh.cpp
  texture_fill.cpp
  section_edit.cpp
  moments.cpp
  blend.cpp
  optimize.cpp
  fit.cpp)
target_include_directories(fish_geom PUBLIC ${PROJECT_SOURCE_DIR}/src)
# OpenMesh stays inside geom's .cpp files and the private om_mesh.h (no public header includes it). Its headers are included as SYSTEM so its known
# -Wmaybe-uninitialized warnings (third-party) do not drown ours.
get_target_property(FISH_OPENMESH_INCLUDES OpenMeshCore INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(fish_geom SYSTEM PRIVATE ${FISH_OPENMESH_INCLUDES})
target_link_libraries(fish_geom PUBLIC glm::glm PRIVATE OpenMeshCore fish_warnings)
