# Plain math and data: std, GLM, OpenMesh only.
add_library(fish_geom STATIC
  image.cpp
  part.cpp
  strokes.cpp
  contour.cpp
  project.cpp)
target_include_directories(fish_geom PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(fish_geom PUBLIC glm::glm PRIVATE fish_warnings)
