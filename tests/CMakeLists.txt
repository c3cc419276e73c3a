# GoogleTest suite; each file is one executable, registered with gtest_discover_tests.
include(GoogleTest)

# Under SLGP_SANITIZE: LeakSanitizer ignores the leaks inside Mesa's EGL/GL
# driver (lsan.supp; the tests' `slgp` children inherit it) and any UBSan
# report fails the test. Two properties, because gtest_discover_tests
# flattens a list-valued ENVIRONMENT.
set(slgp_sanitizer_test_properties)
# A whole quick reproduction takes ~9 minutes under the sanitizers.
set(slgp_test_timeout 300)
if(SLGP_SANITIZE)
  set(slgp_test_timeout 1200)
  set(slgp_sanitizer_test_properties
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp"
    ENVIRONMENT_MODIFICATION "UBSAN_OPTIONS=set:print_stacktrace=1:halt_on_error=1")
endif()

function(slgp_add_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data slgp_render GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SLGP_TEST_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
    SLGP_SLGP_EXE="$<TARGET_FILE:slgp>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${slgp_test_timeout} ${slgp_sanitizer_test_properties})
endfunction()

slgp_add_test(rng_test rng_test.cpp)
slgp_add_test(parallel_test parallel_test.cpp)
slgp_add_test(binary_io_test binary_io_test.cpp)
slgp_add_test(colordoor_test colordoor_test.cpp)
# Issue 18: map files; the bundled ColorDoor map reproduces the compiled-in layout.
slgp_add_test(maze_test maze_test.cpp)
slgp_add_test(state_features_test state_features_test.cpp)
slgp_add_test(general_models_test general_models_test.cpp)
add_dependencies(general_models_test slgp)
add_dependencies(maze_test slgp)
slgp_add_test(dataset_test dataset_test.cpp)
slgp_add_test(nn_layers_test nn_layers_test.cpp)
# Issue 32: the dense-layer kernels of every instruction set, bit for bit.
slgp_add_test(dense_kernels_test dense_kernels_test.cpp)
slgp_add_test(nn_losses_test nn_losses_test.cpp)
slgp_add_test(nn_training_test nn_training_test.cpp)
slgp_add_test(nn_checkpoint_test nn_checkpoint_test.cpp)
slgp_add_test(cli_test cli_test.cpp)
add_dependencies(cli_test slgp)
slgp_add_test(models_test models_test.cpp)
slgp_add_test(render_scene_test render_scene_test.cpp)
slgp_add_test(render_gif_test render_gif_test.cpp)
slgp_add_test(render_gl_test render_gl_test.cpp)
target_compile_definitions(render_gl_test PRIVATE SLGP_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")
add_dependencies(render_gl_test slgp)
slgp_add_test(planner_test planner_test.cpp)
slgp_add_test(route_planning_test route_planning_test.cpp)
slgp_add_test(cli_models_test cli_models_test.cpp)
add_dependencies(cli_models_test slgp)
slgp_add_test(language_test language_test.cpp)
add_dependencies(language_test slgp)
# Issue 33: instructions as sets of routes (the constraint grammar).
slgp_add_test(route_constraints_test route_constraints_test.cpp)
add_dependencies(route_constraints_test slgp)
slgp_add_test(multi_wall_test multi_wall_test.cpp)
# Issue 30: generated maps, safe corridors, never stuck, demonstrations around pillars, one to four walls.
slgp_add_test(map_generator_test map_generator_test.cpp)
add_dependencies(map_generator_test slgp)
add_dependencies(multi_wall_test slgp)
slgp_add_test(calibration_test calibration_test.cpp)
add_dependencies(calibration_test slgp)
# Explorer (issue 8): interpreter, script mode, screen composition, TUI end to end (tmux).
slgp_add_test(explorer_test explorer_test.cpp)
target_link_libraries(explorer_test PRIVATE slgp_explorer)
add_dependencies(explorer_test slgp)
slgp_add_test(reproduce_test reproduce_test.cpp)
target_link_libraries(reproduce_test PRIVATE slgp_reproduce_figures)
add_dependencies(reproduce_test slgp)
# Issue 15: every bad input of the hostile-user report through the real program.
slgp_add_test(bad_input_test bad_input_test.cpp)
add_dependencies(bad_input_test slgp)
slgp_add_test(cli_coverage_test cli_coverage_test.cpp)
add_dependencies(cli_coverage_test slgp)
# Issue 16: code shape. No function in app/, engine/, render/ or data/ is longer than 120 lines
# (tools/function_lengths.py --top 20 lists the longest).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME CodeShape.NoFunctionLongerThan120Lines
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/function_lengths.py --max 120 app engine render data python/src
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Issue 19: sessions, compare, mouse, log scroll, animations, and the TUI doing them.
slgp_add_test(explorer_features_test explorer_features_test.cpp)
target_link_libraries(explorer_features_test PRIVATE slgp_explorer)
add_dependencies(explorer_features_test slgp)

# Everything `ctest` runs, for `./setup.sh test` (which builds this target
# and the program, not the benchmarks; .ci/run builds those after it).
get_property(slgp_test_targets DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
add_custom_target(slgp_tests)
add_dependencies(slgp_tests slgp ${slgp_test_targets})
if(TARGET slgp_python)
  add_dependencies(slgp_tests slgp_python)  # the pytest files import it
endif()
