cmake_minimum_required(VERSION 3.25)
project(relief VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(RELIEF_WERROR "Treat warnings as errors" OFF)
option(RELIEF_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(RELIEF_BUILD_TESTS "Build the tests" ON)
option(RELIEF_BUILD_BENCH "Build the benchmarks" ON)
option(RELIEF_FUZZ "Build only the libFuzzer targets of tests/fuzz (clang)" OFF)
# Shared, versioned libraries (installed with a CMake package); the fuzzing
# tree links them statically.
if(RELIEF_FUZZ)
  set(relief_shared_default OFF)
else()
  set(relief_shared_default ON)
endif()
option(RELIEF_SHARED "Build the libraries as shared libraries" ${relief_shared_default})
# OFF: no relief::stimuli_gl, no relief view / relief run / --backend gl, and
# no GLFW, OpenGL, libepoxy or Dear ImGui needed.
option(RELIEF_WITH_GL "Build the OpenGL and window parts" ON)
# The Python module (python/); not in the sanitizer tree, whose module no
# ordinary interpreter could load.
if(RELIEF_SANITIZE OR RELIEF_FUZZ)
  set(relief_python_default OFF)
else()
  set(relief_python_default ON)
endif()
option(RELIEF_PYTHON "Build the Python module (python/)" ${relief_python_default})

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(ReliefHelpers)

# Every dependency, found once here (Debian 12 packages, see scripts/setup.sh).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(tinyobjloader CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(Ceres 2.1 CONFIG REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)  # SHA-256 (analysis inputs, protocols, stimuli)
if(RELIEF_WITH_GL)
  find_package(glfw3 3.3 CONFIG REQUIRED)
  find_package(OpenGL REQUIRED)
endif()
# OpenImageIO through pkg-config: Debian's CMake config of OIIO 2.4 names
# an OpenCV include folder that only exists with libopencv-dev installed.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO>=2.4)
if(RELIEF_WITH_GL)
  pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
endif()
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
if(RELIEF_BUILD_TESTS OR RELIEF_BUILD_BENCH)
  find_package(GTest CONFIG REQUIRED)
endif()
if(RELIEF_WITH_GL)
  # Xlib: relief run's photodiode reads the window back from the X server;
  # relief view's e2e test drives it.
  pkg_check_modules(X11 REQUIRED IMPORTED_TARGET x11)
endif()
if(RELIEF_PYTHON AND NOT RELIEF_FUZZ)
  # Debian's interpreter (its python3-numpy, -pandas, -pytest), not another
  # one that comes first on PATH.
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the relief module")
  endif()
  find_package(Python3 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.10 CONFIG REQUIRED)
endif()
if(RELIEF_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
endif()

# The fuzzing tree (scripts/fuzz.sh): the libraries the fuzz targets need,
# instrumented for libFuzzer, ASan and UBSan, and the targets; nothing else.
if(RELIEF_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RELIEF_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(base)
  add_subdirectory(stimuli)
  add_subdirectory(analysis)
  add_subdirectory(protocols)
  add_subdirectory(tests/fuzz)
  return()
endif()

add_subdirectory(base)
add_subdirectory(stimuli)
if(RELIEF_WITH_GL)
  add_subdirectory(stimuli/gl)
endif()
add_subdirectory(protocols)
add_subdirectory(analysis)
add_subdirectory(app)
if(RELIEF_PYTHON)
  add_subdirectory(python)
endif()

# cmake --install: cmake/ReliefInstall.cmake.
relief_install_executable(relief)
if(RELIEF_WITH_GL)
  relief_install_package()
else()
  relief_install_package(DISABLED_COMPONENTS "stimuli_gl=RELIEF_WITH_GL=OFF")
endif()

if(RELIEF_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RELIEF_BUILD_BENCH)
  add_subdirectory(bench)
endif()
