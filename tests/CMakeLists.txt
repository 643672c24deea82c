find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# Shared test data: ../shared/data/fish next to the repository (FISH_DATA_DIR overrides).
set(FISH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data/fish" CACHE PATH "Folder of the shared fish photo set")

# fish_add_gtest(<name> SOURCES ... LIBS ... [LABELS ...])
function(fish_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main fish_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR})
  target_compile_definitions(${name} PRIVATE FISH_DATA_DIR="${FISH_DATA_DIR}"
    FISH_SOURCE_DIR="${PROJECT_SOURCE_DIR}" FISH_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

foreach(sub geom seg io gl editor app bench blender)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt")
    add_subdirectory(${sub})
  endif()
endforeach()
