# libFuzzer targets for the readers of untrusted input (issue 15): the dataset
# file, the model checkpoints, the instruction analyser, the calibration
# threshold JSON, map files, animated GIFs and explorer session files. A separate CMake project, so the product's default build is
# untouched; it adds the top-level project as a subdirectory and compiles the
# libraries it needs with the fuzzing instrumentation. Use fuzz/run.sh:
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++
#   cmake --build build-fuzz --target fuzz_dataset fuzz_checkpoint ...
cmake_minimum_required(VERSION 3.25)
project(slgp_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang++ with libFuzzer (Debian package: clang); "
                      "configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# Assertions stay on: an assert a file or an instruction can trip is a finding.
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Fuzz CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_FUZZ "-O2 -g")

# Every object (product libraries included) gets coverage instrumentation and
# both sanitizers. UBSan reports stay recoverable so that fuzz/known_findings.supp
# can silence a finding already reported; every other report is fatal
# (halt_on_error=1 in fuzz_util.h's __ubsan_default_options), so libFuzzer saves the input.
set(SLGP_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
add_compile_options(${SLGP_FUZZ_FLAGS})
add_link_options(-fsanitize=address,undefined)

# The product, without its tests and benchmarks, for any CPU.
set(SLGP_ARCH "")
set(SLGP_SANITIZE OFF)
set(SLGP_BUILD_TESTS OFF)
set(SLGP_BUILD_BENCH OFF)
get_filename_component(SLGP_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
add_subdirectory("${SLGP_ROOT}" slgp EXCLUDE_FROM_ALL)

function(slgp_add_fuzzer name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(${name} PRIVATE SLGP_SOURCE_DIR="${SLGP_ROOT}")
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")
endfunction()

slgp_add_fuzzer(fuzz_dataset dataset_fuzz.cpp)
slgp_add_fuzzer(fuzz_checkpoint checkpoint_fuzz.cpp)
slgp_add_fuzzer(fuzz_instruction instruction_fuzz.cpp)
slgp_add_fuzzer(fuzz_map map_fuzz.cpp)  # issue 18: map files

# The GIF reader (render/gif.h). The render library links EGL/GLES and giflib;
# the reader opens no display.
slgp_add_fuzzer(fuzz_gif gif_fuzz.cpp)
target_link_libraries(fuzz_gif PRIVATE slgp_render)

# The explorer's session files (app/explorer/session_file.h). session_file.cpp
# depends on the engine only, so it is compiled into the target instead of
# linking the explorer library (planners, ncurses, the renderer).
set(SLGP_SESSION_FILE_SOURCE "${SLGP_ROOT}/app/explorer/session_file.cpp")
slgp_add_fuzzer(fuzz_session session_fuzz.cpp "${SLGP_SESSION_FILE_SOURCE}")
target_include_directories(fuzz_session PRIVATE "${SLGP_ROOT}/app")

# The threshold reader: the new parser when the engine has it (issue 15), else
# the fields planning_models.cpp's read_threshold takes from the JSON.
set(SLGP_THRESHOLD_HEADER "${SLGP_ROOT}/engine/include/slgp/engine/planner/threshold_file.h")
if(EXISTS "${SLGP_THRESHOLD_HEADER}")
  slgp_add_fuzzer(fuzz_threshold threshold_fuzz.cpp)
  target_compile_definitions(fuzz_threshold PRIVATE SLGP_HAVE_THRESHOLD_FILE=1)
  get_target_property(engine_sources slgp_engine SOURCES)
  if(NOT "src/planner/threshold_file.cpp" IN_LIST engine_sources)
    # Not yet listed in engine/CMakeLists.txt: compile it into the target.
    target_sources(fuzz_threshold PRIVATE "${SLGP_ROOT}/engine/src/planner/threshold_file.cpp")
    target_include_directories(fuzz_threshold PRIVATE ${XXHASH_INCLUDE_DIR})
  endif()
else()
  slgp_add_fuzzer(fuzz_threshold threshold_fuzz.cpp)
endif()

# Writes the seed corpus (fuzz/corpus/) from the product's own writers.
add_executable(fuzz_make_corpus make_corpus.cpp "${SLGP_SESSION_FILE_SOURCE}")
target_link_libraries(fuzz_make_corpus PRIVATE slgp_engine slgp_data slgp_render)
target_include_directories(fuzz_make_corpus PRIVATE "${SLGP_ROOT}/app")
target_compile_definitions(fuzz_make_corpus PRIVATE SLGP_SOURCE_DIR="${SLGP_ROOT}")
set_target_properties(fuzz_make_corpus PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}")

add_custom_target(fuzz_all DEPENDS fuzz_dataset fuzz_checkpoint fuzz_instruction fuzz_threshold fuzz_map
                           fuzz_gif fuzz_session fuzz_make_corpus)
