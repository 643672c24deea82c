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

# Tests that run the fishmodel executable (FISHMODEL_EXE) as a child process: fish_add_cli_gtest(<name> <source>
# <label>).
function(fish_add_cli_gtest name source label)
  fish_add_gtest(${name} SOURCES ${source} LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json LABELS ${label})
  target_compile_definitions(${name} PRIVATE FISHMODEL_EXE="$<TARGET_FILE:fishmodel>")
  add_dependencies(${name} fishmodel)
endfunction()

# `db add|list` and `fit` (database round trip, known-blend recovery, the --iterations 0 baseline, the saved model's
# render, bad inputs), run as child processes on synthetic models.
fish_add_cli_gtest(fit_cli_tests fit_cli_test.cpp fit)

# The fit on fish it has never seen: leave-one-out on the shared fish through build, segment, fit and render
# (issue 9). Label "heavy" (tools/sanitize.sh skips it): minutes under a sanitizer.
fish_add_cli_gtest(fit_loo_tests fit_loo_test.cpp heavy)

# `db remove|rename` (remove then list, rename keeps the bytes, refused calls change nothing).
fish_add_cli_gtest(db_cli_tests db_cli_test.cpp cli)

# The bad-input catalogue (issue 5): one ctest per case, each a fishmodel child process in its own folder (exit
# code, message, no signal, the folder byte-identical afterwards).
fish_add_cli_gtest(bad_input_tests bad_input_test.cpp cli)

# Concurrent `db add|remove|rename|list` child processes on one database folder, and its lock (issue 8).
fish_add_cli_gtest(concurrency_tests concurrency_test.cpp cli)

# Failures part way (file-size limits, a full tmpfs, a late part), two segments racing on one folder, links as -o,
# the no-argument pipeline (issue 8).
fish_add_cli_gtest(partial_failure_tests partial_failure_test.cpp cli)

# `blend` (no target): the editor's blend, one-hot = the model's own silhouette, --morph through the Khronos
# validator, bad inputs (exit code, one line, nothing written), run as child processes on synthetic models.
fish_add_cli_gtest(blend_cli_tests blend_cli_test.cpp blend)
target_compile_definitions(blend_cli_tests PRIVATE FISH_NODE_EXECUTABLE="${FISH_NODE_EXECUTABLE}")

# The media catalogue (issue 8: EXIF orientation, truncated JPEGs, renders without threads, GL size limits,
# strips, OS/2 bitmaps, memory): one ctest per case with its peak RSS checked; it makes its own JPEGs (OpenCV).
fish_add_cli_gtest(bad_input_media_tests bad_input_media_test.cpp cli)
target_link_libraries(bad_input_media_tests PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
