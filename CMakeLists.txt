# SLGP Explorer: Safe Language-Guided Planning in C++.
# Libraries: engine (simulator, neural-net core, utilities), data (datasets),
# render (figures and text maps); the `slgp` program lives in app/, the
# Python module in python/.
cmake_minimum_required(VERSION 3.25)
project(slgp_explorer VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The instruction set of everything but the dense-layer kernels, which exist
# once per set and are chosen at run time (engine/nn/cpu_features.h):
# x86-64-v3 (AVX2 + FMA) gives one binary for AVX2-only and AVX-512 machines;
# native builds for this CPU only; empty leaves the compiler's default.
set(SLGP_ARCH "x86-64-v3" CACHE STRING "-march= for the whole build but the per-instruction-set kernels")
option(SLGP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SLGP_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SLGP_BUILD_BENCH "Build the benchmarks in bench/" ON)
# Off by default under the sanitizers (an ASan module does not load into an ordinary interpreter).
if(SLGP_SANITIZE)
  option(SLGP_BUILD_PYTHON "Build the Python module `slgp` (python/, pybind11)" OFF)
else()
  option(SLGP_BUILD_PYTHON "Build the Python module `slgp` (python/, pybind11)" ON)
endif()
# Unity builds: the sources of a target compiled eight to a translation unit,
# so the heavy headers (CLI11, nlohmann-json, fmt, Eigen) are parsed and their
# templates instantiated once per eight files, not once per file (a fresh
# build of the program: 394 s without, 147 s with, docs/BENCHMARKS.md).
option(SLGP_UNITY_BUILD "Compile each target's sources eight to a translation unit" ON)
set(CMAKE_UNITY_BUILD ${SLGP_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)

# ccache, when installed, for every compile (set CMAKE_CXX_COMPILER_LAUNCHER to override).
find_program(SLGP_CCACHE ccache)
if(SLGP_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${SLGP_CCACHE}")
endif()

set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
if(SLGP_SANITIZE)
  # The sanitizers' recommended level, assertions on (-O3 compiles about twice
  # as slowly for the same findings).
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g")
else()
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O3 -g -DNDEBUG")
endif()

# The Python module is a shared library that links the static ones.
if(SLGP_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

add_library(slgp_options INTERFACE)
target_compile_options(slgp_options INTERFACE -Wall -Wextra)
# GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512 kernels
# (GCC bug 105593); the warning is off for the whole project, not per file.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(slgp_options INTERFACE -Wno-maybe-uninitialized)
endif()
if(SLGP_ARCH)
  target_compile_options(slgp_options INTERFACE -march=${SLGP_ARCH})
endif()
if(SLGP_SANITIZE)
  target_compile_options(slgp_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(slgp_options INTERFACE -fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)

if(SLGP_BUILD_TESTS)
  enable_testing()  # before python/, which registers its pytest files
endif()

add_subdirectory(engine)
add_subdirectory(data)
add_subdirectory(render)
add_subdirectory(app)
if(SLGP_BUILD_PYTHON)
  add_subdirectory(python)
endif()

if(SLGP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SLGP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
