# FISH_FUZZ: libFuzzer targets for the file loaders (tests/fuzz, run by tools/fuzz.sh, results in docs/fuzzing.md).
# Included from the top-level CMakeLists.txt before its FISH_SANITIZE block. With the option on, every library is
# built with the FISH_SANITIZE flags (ASan + UBSan) plus -fsanitize=fuzzer-no-link (coverage instrumentation, so
# libFuzzer sees fish_geom, fish_seg, fish_io and the tinygltf implementation compiled in fish_io); the fuzz targets
# link -fsanitize=fuzzer. Build only the fuzz targets (`cmake --build B --target fuzz`): GL, editor and app are
# configured as usual but not needed.
option(FISH_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only; implies FISH_SANITIZE)" OFF)
if(FISH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FISH_FUZZ=ON needs clang (libFuzzer); configure with CC=clang CXX=clang++ "
                        "(got ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION})")
  endif()
  set(FISH_SANITIZE ON)  # the same ASan + UBSan flags as tools/sanitize.sh (normal variable over the cache option)
  add_compile_options(-fsanitize=fuzzer-no-link)
  # Added here, before the FISH_SANITIZE block sets its flags: the fuzz targets take their compile and link options
  # from fish_io's (see tests/fuzz/CMakeLists.txt), so both stay the same as the libraries'.
  add_subdirectory(tests/fuzz)
endif()
