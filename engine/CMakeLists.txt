# engine: the maze simulator (map files, ColorDoor bundled), the neural-net core, RNG and binary I/O.
# Knows nothing of terminals, GL or the command line.
add_library(slgp_engine
  src/rng.cpp
  src/text.cpp
  src/maze.cpp
  src/maze_simulator.cpp
  src/maze_corridors.cpp
  src/maze_generator.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/bundled_maps.cpp
  src/parallel.cpp
  src/binary_io.cpp
  src/colordoor.cpp
  src/nn/layers.cpp
  src/nn/losses.cpp
  src/nn/adam.cpp
  src/nn/mlp.cpp
  src/nn/data_parallel.cpp
  src/nn/checkpoint.cpp
  src/nn/cpu_features.cpp
  src/nn/dense_kernels.cpp
  src/nn/sparse_input.cpp
  src/nn/dense_kernels_generic.cpp
  src/nn/dense_kernels_avx2.cpp
  src/nn/dense_kernels_avx512.cpp
  src/nn/dense_kernels_avx512bf16.cpp
  src/nn/dense_kernels_bf16.cpp
  src/models/normalizer.cpp
  src/models/state_features.cpp
  src/models/state_input.cpp
  src/models/model_map.cpp
  src/models/world_model.cpp
  src/models/training_loop.cpp
  src/models/train_world_model.cpp
  src/models/state_latent_network.cpp
  src/models/supervised_trainer.cpp
  src/models/safety_classifier.cpp
  src/models/action_decoder.cpp
  src/planner/param_table.cpp
  src/planner/threshold_file.cpp
  src/planner/planning_models.cpp
  src/planner/route_field.cpp
  src/planner/cem_planner.cpp
  src/planner/baselines.cpp
  src/planner/planner.cpp
  src/planner/episode.cpp
)
# The dense-layer kernels, once per instruction set, chosen at run time
# (nn/cpu_features.h); each file gets exactly its set's flags.
# (Never in a unity batch: another file's inline functions, compiled for that
# set, could be the copy the linker keeps for every caller.)
set_source_files_properties(src/nn/dense_kernels_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma;-mno-avx512f"
  SKIP_UNITY_BUILD_INCLUSION ON)
set_source_files_properties(src/nn/dense_kernels_avx512.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl" SKIP_UNITY_BUILD_INCLUSION ON)
set_source_files_properties(src/nn/dense_kernels_avx512bf16.cpp PROPERTIES
  COMPILE_OPTIONS "-mavx2;-mfma;-mavx512f;-mavx512bw;-mavx512dq;-mavx512vl;-mavx512bf16" SKIP_UNITY_BUILD_INCLUSION ON)
set_source_files_properties(src/nn/dense_kernels_generic.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# The bundled map, compiled in from its file; editing the file re-runs CMake.
set(SLGP_COLORDOOR_MAP_FILE "${PROJECT_SOURCE_DIR}/assets/maps/colordoor.map")
file(READ "${SLGP_COLORDOOR_MAP_FILE}" SLGP_COLORDOOR_MAP)
configure_file(src/bundled_maps.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/bundled_maps.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${SLGP_COLORDOOR_MAP_FILE}")
target_include_directories(slgp_engine PUBLIC include PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(slgp_engine PUBLIC slgp_options Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE ${XXHASH_LIBRARY})
# Language (issue 6): lexicon, hashed bag-of-words encoder, corpus generator,
# demonstrations, prototypical aligner, route-specific evaluation episodes.
target_sources(slgp_engine PRIVATE
  src/language/lexicon.cpp
  src/language/instruction_text.cpp
  src/language/encoder.cpp
  src/language/corpus.cpp
  src/language/demonstrations.cpp
  src/language/aligner.cpp
  src/language/route_episodes.cpp
  src/language/route_constraints.cpp
  src/language/constraint_corpus.cpp
)
# Calibration (issue 7): binomial statistics and Clopper–Pearson, selective
# risk and fixed-sequence threshold selection, planner data, L_c, bounds, report.
target_sources(slgp_engine PRIVATE
  src/calibration/statistics.cpp
  src/calibration/selective_risk.cpp
  src/calibration/planner_data.cpp
  src/calibration/lipschitz.cpp
  src/calibration/calibration.cpp
)
