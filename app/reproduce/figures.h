// The paper's figures from the reproduction's outputs, drawn through the
// off-screen renderer: Figure 2 (FSR random vs planner), Figure 3 (safe mass
// per iteration with the α·p_min line), Figure 4 (route confusion matrices
// of cem, slgp and slgp_lang), Figure 5 (results summary bars), Figure 6
// (success vs wall contact with the ideal region), Figure 7 (ablation
// heatmaps) and a maze per route with the executed paths. Scenes are built
// first (CPU only); rendering needs EGL and fails with the renderer's
// message when there is no display.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "profile.h"
#include "slgp/engine/maze.h"
#include "slgp/render/plot.h"
#include "slgp/render/scene.h"

namespace slgp::app::reproduce {

struct FigureScene {
  std::string file;  // e.g. "fig2_fsr.png"
  render::Scene scene;
};

// What the figures are drawn from: the built report.json and the seeds'
// outputs, read from the seed folders by figure_inputs (or made up by a test).
struct FigureInputs {
  nlohmann::ordered_json report;
  Profile profile;                                        // the report's profile
  std::vector<nlohmann::ordered_json> safemass, routes;  // eval/safemass.json, eval/routes.json of the seeds that have them
  // Figure 7: each seed's ablation cells that exist (eval/ablations/KEY.json), by cell key.
  std::vector<std::map<std::string, nlohmann::ordered_json>> ablations;
  maze::Maze maze = maze::bundled_colordoor();  // the seeds' map (DIR/seed-S/map.map)
  std::string seed_name;                        // the first seed folder's name (the route mazes' titles)
  render::FigureStyle style;                    // with its font loaded
};
FigureInputs figure_inputs(const std::vector<std::string>& seed_dirs, const nlohmann::ordered_json& report);

// Every figure of the report, in figure_files order.
std::vector<FigureScene> build_figures(const FigureInputs& inputs);
// The same from the seed folders and the built report.json.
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
