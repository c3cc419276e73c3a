# render: figures as CPU-side scenes, and text renderings of the maze.
# Depends on engine types only; nothing in engine or data depends on it.
#   scene, font, tessellation, plot helpers, figure composers: pure CPU
#   gl_renderer + egl_context: the EGL / OpenGL ES 3 off-screen backend
#   stb_impl: stb_image_write (PNG, deflate by zlib), stb_truetype, stb_image
#   gif, gif_palette: animated GIFs through giflib (libgif-dev)
find_path(STB_INCLUDE_DIR stb_truetype.h PATH_SUFFIXES stb REQUIRED)
find_package(ZLIB REQUIRED)
# FindOpenGL learnt GLES3 only in CMake 3.27; Debian 12 has 3.25, so find the
# glvnd dispatch libraries (libegl-dev, libgles-dev) directly.
find_path(EGL_INCLUDE_DIR EGL/egl.h REQUIRED)
find_path(GLES3_INCLUDE_DIR GLES3/gl3.h REQUIRED)
find_library(EGL_LIBRARY EGL REQUIRED)
find_library(GLES_LIBRARY GLESv2 REQUIRED)
# giflib: Debian 12's libgif-dev ships no pkg-config file, so find the header and library directly.
find_path(GIF_INCLUDE_DIR gif_lib.h)
find_library(GIF_LIBRARY gif)
if(NOT GIF_INCLUDE_DIR OR NOT GIF_LIBRARY)
  message(FATAL_ERROR "giflib not found (gif_lib.h: ${GIF_INCLUDE_DIR}, libgif: ${GIF_LIBRARY}): "
                      "install the Debian package libgif-dev (./setup.sh does)")
endif()

add_library(slgp_render
  src/ascii_map.cpp
  src/assets.cpp
  src/color.cpp
  src/image.cpp
  src/gif.cpp
  src/gif_palette.cpp
  src/font.cpp
  src/scene.cpp
  src/tessellate.cpp
  src/plot.cpp
  src/figure_maze.cpp
  src/figure_charts.cpp
  src/figure_grids.cpp
  src/demo_figures.cpp
  src/egl_context.cpp
  src/gl_renderer.cpp
  src/stb_impl.cpp
)
target_include_directories(slgp_render PUBLIC include PRIVATE ${STB_INCLUDE_DIR} ${EGL_INCLUDE_DIR} ${GLES3_INCLUDE_DIR} ${GIF_INCLUDE_DIR})
target_link_libraries(slgp_render PUBLIC slgp_engine PRIVATE ${EGL_LIBRARY} ${GLES_LIBRARY} ${GIF_LIBRARY} ZLIB::ZLIB)
# The source tree's assets/ is the last place find_asset() looks.
target_compile_definitions(slgp_render PRIVATE SLGP_SOURCE_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets")
# Third-party code: not held to the project's warning flags.
set_source_files_properties(src/stb_impl.cpp PROPERTIES COMPILE_OPTIONS "-w" SKIP_UNITY_BUILD_INCLUSION ON)
# Sanitizer builds keep the EGL/GL driver loaded until exit (egl_context.cpp),
# so LeakSanitizer can name its libraries; only this file gets the define.
if(SLGP_SANITIZE)
  set_source_files_properties(src/egl_context.cpp PROPERTIES COMPILE_DEFINITIONS SLGP_SANITIZER_BUILD)
endif()
