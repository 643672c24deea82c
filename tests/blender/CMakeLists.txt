# Models of every shared fish, built once by the current fishmodel (fixture), then checked where artists use them:
#  - the Khronos glTF validator with 0 errors and 0 warnings (node, tests/io/gltf_validate.mjs --no-warnings);
#  - Blender (bpy from PyPI in tests/blender/.venv, tools/setup.sh --tests): manifold solids, no coincident faces,
#    a Cycles render without black patches, the same silhouette as `fishmodel render` (blender_check.py).
set(FISH_SHARED_MODELS_DIR "${CMAKE_CURRENT_BINARY_DIR}/models")
add_test(NAME shared_fish_models
  COMMAND bash "${PROJECT_SOURCE_DIR}/tools/build_shared_fish.sh" $<TARGET_FILE:fishmodel> "${FISH_DATA_DIR}"
    "${FISH_SHARED_MODELS_DIR}")
set_tests_properties(shared_fish_models PROPERTIES LABELS "blender;app" FIXTURES_SETUP shared_fish_models)

if(FISH_NODE_EXECUTABLE)
  add_test(NAME shared_fish_gltf_validator
    COMMAND sh -c "exec \"$0\" \"$1\" --no-warnings \"$2\"/*.glb" "${FISH_NODE_EXECUTABLE}"
      "${PROJECT_SOURCE_DIR}/tests/io/gltf_validate.mjs" "${FISH_SHARED_MODELS_DIR}")
else()
  add_test(NAME shared_fish_gltf_validator
    COMMAND sh -c "echo 'node (Node.js) not found: install nodejs and run npm ci --prefix tests/io' >&2; exit 1")
endif()
set_tests_properties(shared_fish_gltf_validator PROPERTIES LABELS "node;app" FIXTURES_REQUIRED shared_fish_models)
# three.js' GLTFLoader (npm three, pinned in tests/io/package.json): names, normals, UVs and the viewer convention.
if(FISH_NODE_EXECUTABLE)
  add_test(NAME shared_fish_three_loader
    COMMAND "${FISH_NODE_EXECUTABLE}" "${PROJECT_SOURCE_DIR}/tests/io/three_model_check.mjs" "${FISH_SHARED_MODELS_DIR}")
else()
  add_test(NAME shared_fish_three_loader
    COMMAND sh -c "echo 'node (Node.js) not found: install nodejs and run npm ci --prefix tests/io' >&2; exit 1")
endif()
set_tests_properties(shared_fish_three_loader PROPERTIES LABELS "node;app" FIXTURES_REQUIRED shared_fish_models)

# The venv tools/setup.sh --tests makes; any other Python without bpy makes the test say SKIPPED (exit 77).
if(EXISTS "${PROJECT_SOURCE_DIR}/tests/blender/.venv/bin/python")
  set(FISH_BLENDER_PYTHON_DEFAULT "${PROJECT_SOURCE_DIR}/tests/blender/.venv/bin/python")
else()
  find_program(FISH_BLENDER_PYTHON_DEFAULT NAMES python3.11 python3)
endif()
set(FISH_BLENDER_PYTHON "${FISH_BLENDER_PYTHON_DEFAULT}" CACHE FILEPATH "Python with Blender's bpy module")
if(FISH_BLENDER_PYTHON)
  add_test(NAME blender_glb_check
    COMMAND "${FISH_BLENDER_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/blender_check.py" --fishmodel $<TARGET_FILE:fishmodel>
      --work "${CMAKE_CURRENT_BINARY_DIR}/renders" --json "${CMAKE_CURRENT_BINARY_DIR}/blender_check.json"
      --morph "${CMAKE_BINARY_DIR}/tests/io/morph_samples/morph_targets.glb" --morph-names round,boxy,egg
      "${FISH_SHARED_MODELS_DIR}")
else()
  add_test(NAME blender_glb_check COMMAND sh -c "echo 'SKIPPED: no Python found for the Blender test'; exit 77")
endif()
# Cycles uses both cores; one render at a time keeps the other tests' timing figures meaningful.
set_tests_properties(blender_glb_check PROPERTIES LABELS blender SKIP_RETURN_CODE 77
  FIXTURES_REQUIRED "shared_fish_models;io_morph_samples"
  RUN_SERIAL TRUE TIMEOUT 900)
