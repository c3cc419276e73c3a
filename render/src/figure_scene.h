// A figure drawn on a scene of its own: the options' size (0: the figure's
// default), the resolved style's background and font, the whole image as
// the panel. Shared by the *_figure functions of figure_*.cpp.
#pragma once

#include "slgp/render/figures.h"

namespace slgp::render {

template <typename Data, typename Draw>
Scene standalone_figure(const Data& data, const FigureOptions& options, int default_width, int default_height,
                        Draw draw) {
  const FigureStyle style = resolved(options.style);
  Scene scene(options.width > 0 ? options.width : default_width, options.height > 0 ? options.height : default_height,
              style.background, style.font);
  draw(scene, scene.bounds(), data, style);
  return scene;
}

}  // namespace slgp::render
