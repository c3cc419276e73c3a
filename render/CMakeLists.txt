# render: figures as CPU-side scenes, and text renderings of the maze.
# Depends on engine types only; nothing in engine or data depends on it.
add_library(slgp_render
  src/ascii_map.cpp
)
target_include_directories(slgp_render PUBLIC include)
target_link_libraries(slgp_render PUBLIC slgp_engine)
