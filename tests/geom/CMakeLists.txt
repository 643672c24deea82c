fish_add_gtest(geom_tests
  SOURCES contour_test.cpp strokes_test.cpp
  LIBS fish_geom
  LABELS unit)
