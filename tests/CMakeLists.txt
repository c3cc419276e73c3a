# GoogleTest suite; each file is one executable, registered with gtest_discover_tests.
include(GoogleTest)

function(slgp_add_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE slgp_engine slgp_data slgp_render GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SLGP_TEST_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
    SLGP_SLGP_EXE="$<TARGET_FILE:slgp>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

slgp_add_test(rng_test rng_test.cpp)
slgp_add_test(binary_io_test binary_io_test.cpp)
slgp_add_test(colordoor_test colordoor_test.cpp)
slgp_add_test(dataset_test dataset_test.cpp)
slgp_add_test(nn_layers_test nn_layers_test.cpp)
slgp_add_test(nn_losses_test nn_losses_test.cpp)
slgp_add_test(nn_training_test nn_training_test.cpp)
slgp_add_test(nn_checkpoint_test nn_checkpoint_test.cpp)
slgp_add_test(cli_test cli_test.cpp)
add_dependencies(cli_test slgp)
slgp_add_test(models_test models_test.cpp)
slgp_add_test(planner_test planner_test.cpp)
