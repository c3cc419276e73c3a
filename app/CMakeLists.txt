# The `slgp` program: a thin command-line layer over the libraries. Every
# command lives in the library slgp_cli (cli_app.h: the whole command line as
# a function), which the program's main.cpp and the Python module (python/)
# both run.
add_library(slgp_cli STATIC
  cli_app.cpp
  cli_common.cpp
  resource_budget.cpp
  run_folder.cpp
  env_command.cpp
  maps_command.cpp
  collect_command.cpp
  data_command.cpp
  map_option.cpp
  train_commands.cpp
  plan_commands.cpp
  model_options.cpp
  render_demo_command.cpp
)
# Language (issue 6): train-lang, match, and the aligner lookup shared with evaluate.
target_sources(slgp_cli PRIVATE lang_commands.cpp lang_options.cpp)
target_include_directories(slgp_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(slgp_cli PUBLIC slgp_engine slgp_data slgp_render CLI11::CLI11)
# Calibration (issue 7): calibrate, samplecomplexity.
target_sources(slgp_cli PRIVATE calibrate_commands.cpp calibration_markdown.cpp)
# DAgger refinement of the classifier (issue 9).
target_sources(slgp_cli PRIVATE dagger_command.cpp)
# Explorer (issue 8): the interpreter, screen composition, script mode and the
# ncurses TUI, as a library the tests link; `slgp explore` and `slgp` alone.
set(CURSES_NEED_WIDE TRUE)
set(CURSES_NEED_NCURSES TRUE)
find_package(Curses REQUIRED)
add_library(slgp_explorer STATIC
  explorer/explorer_session.cpp
  explorer/explorer_session_output.cpp
  explorer/explorer_figures.cpp
  explorer/episode_animation.cpp
  explorer/comparison.cpp
  explorer/session_file.cpp
  explorer/screen_picture.cpp
  explorer/screen.cpp
  explorer/line_editor.cpp
  explorer/script_mode.cpp
  explorer/tui.cpp
  explorer/terminal_check.cpp
)
target_include_directories(slgp_explorer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(slgp_explorer PRIVATE ${CURSES_INCLUDE_DIRS})
target_compile_options(slgp_explorer PRIVATE ${CURSES_CFLAGS})
target_link_libraries(slgp_explorer PUBLIC slgp_engine slgp_render PRIVATE ${CURSES_LIBRARIES})
target_sources(slgp_cli PRIVATE explore_command.cpp)
target_link_libraries(slgp_cli PUBLIC slgp_explorer)
# Reproduction pipeline (issue 9): reproduce, report.
# The paper's figures from a reproduction's files, as a library the tests link.
add_library(slgp_reproduce_figures STATIC reproduce/figures.cpp reproduce/json_files.cpp reproduce/profile.cpp
            reproduce/seed_folder.cpp)
target_include_directories(slgp_reproduce_figures PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/reproduce)
target_link_libraries(slgp_reproduce_figures PUBLIC slgp_engine slgp_render)
target_sources(slgp_cli PRIVATE reproduce_command.cpp reproduce/pipeline.cpp reproduce/report.cpp reproduce/report_data.cpp
               reproduce/report_tables.cpp reproduce/report_writer.cpp reproduce/jobs.cpp
               prepare_command.cpp train_general_command.cpp)
target_link_libraries(slgp_cli PUBLIC slgp_reproduce_figures)

add_executable(slgp main.cpp)
target_link_libraries(slgp PRIVATE slgp_cli)
