add_executable(fishmodel
  main.cpp
  cli_common.cpp
  cli_segment.cpp
  cli_model.cpp
  cli_db.cpp
  cli_fit.cpp
  cli_blend.cpp)
target_link_libraries(fishmodel PRIVATE fish_editor fish_gl fish_seg fish_io fish_geom nlohmann_json::nlohmann_json opencv_core
  fish_warnings)
target_compile_definitions(fishmodel PRIVATE FISHMODEL_VERSION="${PROJECT_VERSION}"
  FISHMODEL_SAMPLE_DIR="${PROJECT_SOURCE_DIR}/data/sample")
