# Files: atomic writes, project files (JSON via nlohmann_json) and model files (glTF 2.0 binary via tinygltf), image
# codecs from fish_seg.
add_library(fish_io STATIC
  atomic_file.cpp
  autosave.cpp
  base64.cpp
  file_util.cpp
  folder_lock.cpp
  json_util.cpp
  model_database.cpp
  morph_export.cpp
  model_file.cpp
  project_file.cpp
  segmentation_outputs.cpp
  settings_file.cpp
  staged_folder.cpp
  sha256.cpp
  tinygltf_impl.cpp)
target_link_libraries(fish_io PUBLIC fish_geom PRIVATE fish_seg nlohmann_json::nlohmann_json fish_warnings)
# tinygltf: header only from the TinyGLTF package; its implementation is compiled in tinygltf_impl.cpp (see there
# why we do not link Debian's libtinygltf.so). The same configuration for every source that includes tiny_gltf.h:
# no stb_image (images are decoded by fish_seg after header checks), no external images, no filesystem access.
target_include_directories(fish_io SYSTEM PRIVATE $<TARGET_PROPERTY:TinyGLTF::TinyGLTF,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(fish_io PRIVATE FISHMODEL_VERSION="${PROJECT_VERSION}" TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_NO_EXTERNAL_IMAGE TINYGLTF_NO_FS)
