# The `slgp` program: a thin command-line layer over the libraries.
add_executable(slgp
  main.cpp
  cli_common.cpp
  run_folder.cpp
  env_command.cpp
  collect_command.cpp
  data_command.cpp
  train_commands.cpp
  plan_commands.cpp
  model_options.cpp
  render_demo_command.cpp
)
# Language (issue 6): train-lang, match, and the aligner lookup shared with evaluate.
target_sources(slgp PRIVATE lang_commands.cpp lang_options.cpp)
target_link_libraries(slgp PRIVATE slgp_engine slgp_data slgp_render CLI11::CLI11)
# Calibration (issue 7): calibrate, samplecomplexity.
target_sources(slgp PRIVATE calibrate_commands.cpp)
