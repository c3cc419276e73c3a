// The explorer's screen as a picture: the composed CellGrid drawn cell by
// cell in DejaVu Sans Mono on a dark terminal background, each ink in the
// colour the TUI gives it. `slgp explore --screenshot FILE.png` writes one
// after a script, so the README's screenshot is made by a command anyone
// can run (tools/readme_pictures.sh).
#pragma once

#include "explorer/screen.h"
#include "slgp/render/scene.h"

namespace slgp::explorer {

inline constexpr float kScreenshotFontSize = 15;

render::Scene screen_scene(const CellGrid& grid, float font_size = kScreenshotFontSize);

}  // namespace slgp::explorer
