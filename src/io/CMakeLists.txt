# Files: atomic writes and project files (JSON via nlohmann_json, image codecs from fish_seg).
add_library(fish_io STATIC
  atomic_file.cpp
  base64.cpp
  file_util.cpp
  project_file.cpp
  segmentation_outputs.cpp
  sha256.cpp)
target_link_libraries(fish_io PUBLIC fish_geom PRIVATE fish_seg nlohmann_json::nlohmann_json fish_warnings)
