// The explorer's exported figures (`export KIND FILE`): each a scene built
// from the session's state alone — the maze with the plan, the rollouts of
// the last CEM iteration, the session's route confusion, the safe mass per
// iteration, a comparison's paths — and the episode as a film for
// `export animation`. The renderer lives in a FigureExporter (opened at the
// first export), not in the session.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "explorer/episode_animation.h"
#include "slgp/render/scene.h"

namespace slgp::render {
class Renderer;
}

namespace slgp::explorer {

class ExplorerSession;

// The kinds `export` takes: PNG figures, then "animation" (a GIF).
std::vector<std::string> export_kinds();
// Throws slgp::Error saying what to do first when there is nothing to draw
// (no iteration yet, no finished episode, no comparison).
render::Scene session_figure(const ExplorerSession& session, const std::string& kind);
// The current episode: its executed path and what the planner saw at each step.
EpisodeFilm session_film(const ExplorerSession& session);

// Opens the EGL renderer at its first use and keeps it for later exports.
class FigureExporter {
 public:
  explicit FigureExporter(std::string egl_platform);
  ~FigureExporter();
  render::Renderer& renderer();

 private:
  std::string platform_;
  std::unique_ptr<render::Renderer> renderer_;
};

}  // namespace slgp::explorer
