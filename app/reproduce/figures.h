// The paper's figures from the reproduction's outputs, drawn through the
// off-screen renderer: Figure 2 (FSR random vs planner), Figure 3 (safe mass
// per iteration with the α·p_min line), Figure 4 (route confusion matrices
// of cem, slgp and slgp_lang), Figure 5 (results summary bars), Figure 6
// (success vs wall contact with the ideal region), Figure 7 (ablation
// heatmaps) and a maze per route with the executed paths. Scenes are built
// first (CPU only); rendering needs EGL and fails with the renderer's
// message when there is no display.
#pragma once

#include <string>

#include "slgp/engine/maze.h"
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/render/scene.h"

namespace slgp::app::reproduce {

struct FigureScene {
  std::string file;  // e.g. "fig2_fsr.png"
  render::Scene scene;
};

// Every figure of the report from the seed folders and the built report.json.
std::vector<FigureScene> build_figures(const std::vector<std::string>& seed_dirs, const nlohmann::ordered_json& report);

// The file names build_figures makes (the integration test checks them all).
std::vector<std::string> figure_files(const maze::Maze& maze);

struct FiguresWritten {
  std::vector<std::string> files;
  std::string error;  // empty when every figure was written
};
// Renders into `out_dir`; never throws for a missing display (the error says why).
FiguresWritten render_figures(const std::vector<FigureScene>& figures, const std::string& out_dir);

}  // namespace slgp::app::reproduce
