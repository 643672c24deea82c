# image_io_test encodes its own JPEGs (tests/support/test_images.h): OpenCV directly.
fish_add_gtest(seg_tests
  SOURCES image_io_test.cpp grabcut_test.cpp dataset_test.cpp eye_detect_test.cpp
  LIBS fish_seg fish_geom opencv_core opencv_imgproc opencv_imgcodecs
  LABELS seg)

add_executable(seg_bench seg_bench.cpp)
target_link_libraries(seg_bench PRIVATE fish_seg fish_geom benchmark::benchmark opencv_core opencv_imgproc fish_warnings)
target_compile_definitions(seg_bench PRIVATE FISH_DATA_DIR="${FISH_DATA_DIR}")
