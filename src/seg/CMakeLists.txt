# Segmentation: geom + OpenCV (OpenCV in .cpp files only; public headers speak fish types).
add_library(fish_seg STATIC
  image_io.cpp
  grabcut.cpp
  band_cut.cpp
  eye_detect.cpp)
target_link_libraries(fish_seg PUBLIC fish_geom PRIVATE opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads fish_warnings)
