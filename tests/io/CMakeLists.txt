# Tests of fish_io: atomic writes, SHA-256/base64, project files, segmentation outputs.
fish_add_gtest(io_sha256_base64_test SOURCES sha256_base64_test.cpp
  LIBS fish_io fish_geom LABELS io)
fish_add_gtest(io_atomic_file_test SOURCES atomic_file_test.cpp
  LIBS fish_io fish_geom Threads::Threads LABELS io)
fish_add_gtest(io_project_file_test SOURCES project_file_test.cpp
  LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json LABELS io)
fish_add_gtest(io_segmentation_outputs_test SOURCES segmentation_outputs_test.cpp
  LIBS fish_io fish_seg fish_geom nlohmann_json::nlohmann_json LABELS io)
