# Tests of fish_io: atomic writes, SHA-256/base64, project files, segmentation outputs.
fish_add_gtest(io_sha256_base64_test SOURCES sha256_base64_test.cpp
  LIBS fish_io fish_geom LABELS io)
fish_add_gtest(io_atomic_file_test SOURCES atomic_file_test.cpp
  LIBS fish_io fish_geom Threads::Threads LABELS io)
# Autosave sessions and crash recovery (forks children and SIGKILLs them); UI settings file.
fish_add_gtest(io_autosave_test SOURCES autosave_test.cpp
  LIBS fish_io fish_seg fish_geom Threads::Threads LABELS io)
fish_add_gtest(io_settings_file_test SOURCES settings_file_test.cpp
  LIBS fish_io fish_geom LABELS io)
fish_add_gtest(io_project_file_test SOURCES project_file_test.cpp
  LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json LABELS io)
fish_add_gtest(io_segmentation_outputs_test SOURCES segmentation_outputs_test.cpp
  LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json LABELS io)
# Outputs that appear together (segment): a failure injected at every step of the commit.
fish_add_gtest(io_staged_folder_test SOURCES staged_folder_test.cpp
  LIBS fish_io fish_geom LABELS io)

# Model files (.glb): round trips, the bad-file catalogue, atomic saves.
fish_add_gtest(model_file_tests SOURCES model_file_test.cpp
  LIBS fish_io fish_geom fish_seg nlohmann_json::nlohmann_json LABELS io)
target_compile_definitions(model_file_tests PRIVATE FISHMODEL_VERSION_FOR_TESTS="${PROJECT_VERSION}")

# The Khronos glTF validator on the files we write: model_glb_sample writes them into the build tree, then
# gltf_validate.mjs (node, with the gltf-validator version pinned in package.json/package-lock.json) must report 0
# errors. Needs `npm ci --prefix tests/io` once (tools/setup.sh). Fails, never skips, when node or the package is
# missing: CI must not pass without having validated.
add_executable(model_glb_sample model_glb_sample.cpp)
target_link_libraries(model_glb_sample PRIVATE fish_io fish_geom fish_seg fish_warnings)
set(FISH_GLB_SAMPLE_DIR "${CMAKE_CURRENT_BINARY_DIR}/glb_samples")
add_test(NAME io_model_glb_samples COMMAND model_glb_sample "${FISH_GLB_SAMPLE_DIR}")
set_tests_properties(io_model_glb_samples PROPERTIES LABELS io FIXTURES_SETUP io_glb_samples)
find_program(FISH_NODE_EXECUTABLE node)
if(FISH_NODE_EXECUTABLE)
  add_test(NAME io_model_gltf_validator
    COMMAND "${FISH_NODE_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/gltf_validate.mjs"
      "${FISH_GLB_SAMPLE_DIR}/synthetic_fish.glb" "${FISH_GLB_SAMPLE_DIR}/no_fins.glb")
else()
  add_test(NAME io_model_gltf_validator
    COMMAND sh -c "echo 'node (Node.js) not found: install nodejs and run npm ci --prefix tests/io' >&2; exit 1")
endif()
set_tests_properties(io_model_gltf_validator PROPERTIES LABELS "io;node" FIXTURES_REQUIRED io_glb_samples)

# The model database folder and its index.
fish_add_gtest(io_model_database_test SOURCES model_database_test.cpp
  LIBS fish_io fish_geom fish_seg nlohmann_json::nlohmann_json LABELS io)

# Writers interrupted in forked children (RLIMIT_FSIZE caps at many byte offsets, SIGXFSZ, SIGKILL at random
# moments): project files, model files and the database index always hold the old or the new content and load.
fish_add_gtest(io_interrupt_test SOURCES interrupt_test.cpp
  LIBS fish_io fish_geom fish_seg nlohmann_json::nlohmann_json LABELS io)

# Morph-target export: read back with tinygltf (counts, names, weights); the Khronos validator on a sample.
fish_add_gtest(io_morph_export_test SOURCES morph_export_test.cpp
  LIBS fish_io fish_geom fish_seg LABELS io)
target_include_directories(io_morph_export_test SYSTEM PRIVATE
  $<TARGET_PROPERTY:TinyGLTF::TinyGLTF,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(io_morph_export_test PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
  TINYGLTF_NO_EXTERNAL_IMAGE TINYGLTF_NO_FS)
add_executable(morph_glb_sample morph_glb_sample.cpp)
target_link_libraries(morph_glb_sample PRIVATE fish_io fish_geom fish_seg fish_warnings)
target_include_directories(morph_glb_sample PRIVATE ${PROJECT_SOURCE_DIR}/tests)
set(FISH_MORPH_SAMPLE_DIR "${CMAKE_CURRENT_BINARY_DIR}/morph_samples")
add_test(NAME io_morph_glb_sample COMMAND morph_glb_sample "${FISH_MORPH_SAMPLE_DIR}")
set_tests_properties(io_morph_glb_sample PROPERTIES LABELS io FIXTURES_SETUP io_morph_samples)
if(FISH_NODE_EXECUTABLE)
  add_test(NAME io_morph_gltf_validator
    COMMAND "${FISH_NODE_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/gltf_validate.mjs" --no-warnings
      "${FISH_MORPH_SAMPLE_DIR}/morph_targets.glb")
else()
  add_test(NAME io_morph_gltf_validator
    COMMAND sh -c "echo 'node (Node.js) not found: install nodejs and run npm ci --prefix tests/io' >&2; exit 1")
endif()
set_tests_properties(io_morph_gltf_validator PROPERTIES LABELS "io;node" FIXTURES_REQUIRED io_morph_samples)
# three.js' GLTFLoader (npm three, pinned in package.json) sees the targets, their names and the weights.
if(FISH_NODE_EXECUTABLE)
  add_test(NAME io_morph_three_loader
    COMMAND "${FISH_NODE_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/three_morph_check.mjs"
      "${FISH_MORPH_SAMPLE_DIR}/morph_targets.glb" "round,boxy,egg" "0.5,0.3,0.2")
else()
  add_test(NAME io_morph_three_loader
    COMMAND sh -c "echo 'node (Node.js) not found: install nodejs and run npm ci --prefix tests/io' >&2; exit 1")
endif()
set_tests_properties(io_morph_three_loader PROPERTIES LABELS "io;node" FIXTURES_REQUIRED io_morph_samples)
fish_add_gtest(io_fuzz_regression_test SOURCES fuzz_regression_test.cpp LIBS fish_io fish_seg fish_geom LABELS io)
