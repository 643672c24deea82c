cmake_minimum_required(VERSION 3.25)
project(fishmodel VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(FISH_BUILD_TESTS "Build the tests and benchmarks" ON)
option(FISH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
include(tests/fuzz/FuzzOption.cmake)  # FISH_FUZZ: libFuzzer targets (clang only), see docs/fuzzing.md

if(FISH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for our own targets only (third-party headers come in as SYSTEM includes).
add_library(fish_warnings INTERFACE)
target_compile_options(fish_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)

find_package(PkgConfig REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_package(glm REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(TinyGLTF REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

include(cmake/EmbedFiles.cmake)

# Layers, lowest first (see ../shared/GUIDE.md): geom <- seg, io <- gl <- editor <- app.
foreach(layer geom seg io gl editor app)
  if(EXISTS "${PROJECT_SOURCE_DIR}/src/${layer}/CMakeLists.txt")  # lets one layer build while another is new
    add_subdirectory(src/${layer})
  endif()
endforeach()

if(FISH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
