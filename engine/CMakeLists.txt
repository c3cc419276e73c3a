# engine: the ColorDoor simulator, the neural-net core, RNG and binary I/O.
# Knows nothing of terminals, GL or the command line.
add_library(slgp_engine
  src/rng.cpp
  src/binary_io.cpp
  src/colordoor.cpp
  src/nn/layers.cpp
  src/nn/losses.cpp
  src/nn/adam.cpp
  src/nn/mlp.cpp
  src/nn/checkpoint.cpp
  src/models/normalizer.cpp
  src/models/world_model.cpp
  src/models/training_loop.cpp
  src/models/train_world_model.cpp
  src/models/state_latent_network.cpp
  src/models/supervised_trainer.cpp
  src/models/safety_classifier.cpp
  src/models/action_decoder.cpp
  src/planner/param_table.cpp
  src/planner/planning_models.cpp
  src/planner/cem_planner.cpp
  src/planner/baselines.cpp
  src/planner/planner.cpp
  src/planner/episode.cpp
)
target_include_directories(slgp_engine PUBLIC include PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(slgp_engine PUBLIC slgp_options Eigen3::Eigen fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE ${XXHASH_LIBRARY})
