# The `slgp` program: a thin command-line layer over the libraries.
add_executable(slgp
  main.cpp
  cli_common.cpp
  run_folder.cpp
  env_command.cpp
  collect_command.cpp
  data_command.cpp
  train_commands.cpp
)
target_link_libraries(slgp PRIVATE slgp_engine slgp_data slgp_render CLI11::CLI11)
