# The fishmodel executable's command-line contract, run as a child process.
fish_add_gtest(cli_tests
  SOURCES cli_test.cpp
  LIBS fish_seg fish_geom nlohmann_json::nlohmann_json
  LABELS cli)
target_compile_definitions(cli_tests PRIVATE FISHMODEL_EXE="$<TARGET_FILE:fishmodel>"
  FISHMODEL_SAMPLE_TRUTH="${PROJECT_SOURCE_DIR}/data/sample/fish_mask.png")
add_dependencies(cli_tests fishmodel)

# `build` and `render` on every shared fish photo (silhouette IoU against the truth and segment's body mask) and
# their bad inputs, run as child processes.
fish_add_gtest(model_cli_tests
  SOURCES model_cli_test.cpp
  LIBS fish_seg fish_geom nlohmann_json::nlohmann_json
  LABELS model)
# Each fish's .glb also goes through the Khronos validator (node; FISH_NODE_EXECUTABLE is found in tests/io).
target_compile_definitions(model_cli_tests PRIVATE FISHMODEL_EXE="$<TARGET_FILE:fishmodel>"
  FISH_NODE_EXECUTABLE="${FISH_NODE_EXECUTABLE}")
add_dependencies(model_cli_tests fishmodel)

# `db add|list` and `fit` (database round trip, known-blend recovery, the --iterations 0 baseline, the saved model's
# render, bad inputs), run as child processes on synthetic models.
fish_add_gtest(fit_cli_tests
  SOURCES fit_cli_test.cpp
  LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json
  LABELS fit)
target_compile_definitions(fit_cli_tests PRIVATE FISHMODEL_EXE="$<TARGET_FILE:fishmodel>")
add_dependencies(fit_cli_tests fishmodel)
