fish_add_gtest(geom_tests
  SOURCES contour_test.cpp strokes_test.cpp texture_fill_test.cpp
  LIBS fish_geom
  LABELS unit)

fish_add_gtest(model_tests
  SOURCES spline_test.cpp model_test.cpp dataset_model_test.cpp
  LIBS fish_geom fish_seg
  LABELS unit)

add_executable(model_bench model_bench.cpp)
target_link_libraries(model_bench PRIVATE fish_geom fish_seg benchmark::benchmark fish_warnings)
target_compile_definitions(model_bench PRIVATE FISH_DATA_DIR="${FISH_DATA_DIR}")

# Blendshapes: canonical layout, blends, the missing-fin rule, the body silhouette path, the CPU rasteriser oracle.
fish_add_gtest(blend_tests
  SOURCES blend_test.cpp
  LIBS fish_geom
  LABELS unit)

# Weight optimisers: the paper's method, the simplex descent, known-weight recovery on the CPU objective.
fish_add_gtest(optimize_tests
  SOURCES optimize_test.cpp
  LIBS fish_geom
  LABELS unit)

# Blends and weight fitting on the shared photo set's fish (truth masks built as bodies).
fish_add_gtest(blend_dataset_tests
  SOURCES blend_dataset_test.cpp
  LIBS fish_geom fish_seg
  LABELS unit)

# Fins re-attached on blended bodies: the root-to-body gap of 2- and 3-model blends of the shared fish (segmented
# from their scribbles and built once per process).
fish_add_gtest(fin_attach_tests
  SOURCES fin_attach_test.cpp
  LIBS fish_geom fish_seg
  LABELS unit)

# The fit use case on the CPU objective: known-weight recovery on the shared fish (built in-process with GrabCut),
# a tail stub, saved = fitted at two sizes, facing, chosen models and top-K, the one-hot guard, bad options.
fish_add_gtest(fit_tests
  SOURCES fit_test.cpp
  LIBS fish_geom fish_seg
  LABELS unit)
