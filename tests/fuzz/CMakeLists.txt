# libFuzzer targets (FISH_FUZZ=ON, see FuzzOption.cmake and docs/fuzzing.md). Each reads one file's bytes:
#   fuzz_model     fish::io::decodeModelGlb (.glb: GLB container, JSON, tinygltf, our checks, embedded PNGs)
#   fuzz_project   fish::io::parseProject (.fishproj: JSON, base64, SHA-256, embedded PNGs)
#   fuzz_photo     fish::seg::readImageHeader + decodePhoto (PNG, JPEG, BMP, TIFF, WebP, PNM through OpenCV)
#   fuzz_scribble  fish::seg::decodeScribble (the scribble PNG decoder), at the size its header states
# fuzz_seeds OUT_DIR writes the seed corpora (small valid files of each kind) into OUT_DIR/<target>/.
# OpenCV and its codecs are Debian's, not instrumented: their memory errors are still caught by ASan's allocator
# and interceptors, but libFuzzer gets coverage only from our code, tinygltf and the header-only libraries.
add_custom_target(fuzz)

# This directory is added early (see FuzzOption.cmake), before the top level's find_package calls: the packages
# used here directly are found here too.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
find_package(nlohmann_json 3 REQUIRED)

# It is also added before the top-level FISH_SANITIZE block, so its targets copy the
# compile and link options every library got from the top level (ASan, UBSan, -fsanitize=fuzzer-no-link).
function(fish_like_libraries name)
  target_compile_options(${name} PRIVATE $<TARGET_PROPERTY:fish_io,COMPILE_OPTIONS>)
  target_link_options(${name} PRIVATE $<TARGET_PROPERTY:fish_io,LINK_OPTIONS>)
endfunction()

function(fish_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  fish_like_libraries(${name})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} fish_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(fuzz ${name})
endfunction()

fish_add_fuzzer(fuzz_model SOURCES fuzz_model.cpp LIBS fish_io fish_seg fish_geom)
fish_add_fuzzer(fuzz_project SOURCES fuzz_project.cpp LIBS fish_io fish_seg fish_geom)
fish_add_fuzzer(fuzz_photo SOURCES fuzz_photo.cpp LIBS fish_seg fish_geom opencv_core)
fish_add_fuzzer(fuzz_scribble SOURCES fuzz_scribble.cpp LIBS fish_seg fish_geom opencv_core)

# The seed writer is an ordinary program (linked without libFuzzer's main); it builds the synthetic models and
# projects of the io tests.
add_executable(fuzz_seeds fuzz_seeds.cpp)
fish_like_libraries(fuzz_seeds)
target_link_libraries(fuzz_seeds PRIVATE fish_io fish_seg fish_geom opencv_core opencv_imgproc opencv_imgcodecs
  nlohmann_json::nlohmann_json fish_warnings)
target_include_directories(fuzz_seeds PRIVATE ${PROJECT_SOURCE_DIR}/tests/io ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(fuzz fuzz_seeds)
