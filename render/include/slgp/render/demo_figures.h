// Synthetic data for one figure of each kind, shaped like the paper's Figures
// 3–7 and the explorer's maze view. `slgp render-demo` draws them so anyone can
// check the renderer on their machine; the golden tests and the benchmark use
// the same scenes. Deterministic: the same seed gives the same figures.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "slgp/render/figures.h"

namespace slgp::render {

// A maze with a partly executed route, 120 CEM samples from the agent, 12 elites
// and the best plan, simulated with the ColorDoor dynamics.
MazeFigureData demo_maze_data(uint64_t seed = 7);
// Safe mass per CEM iteration with and without the mixture update, the α·p_min bound dashed.
LinePlotData demo_line_plot_data(uint64_t seed = 7);
// A 9-route confusion matrix, 3 episodes per route.
ConfusionMatrixData demo_confusion_data();
// Success rate and route accuracy per method, with error bars, one method hatched.
BarChartData demo_bar_chart_data();
// Success rate against wall contact per method, the ideal region shaded.
ScatterData demo_scatter_data();
// Route accuracy over constraint weight × language weight, the best cell boxed.
HeatmapData demo_heatmap_data();

struct NamedScene {
  std::string name;  // file stem: "maze", "confusion_matrix", "line_plot", ...
  Scene scene;
};
// One scene of each kind, in a fixed order.
std::vector<NamedScene> demo_figures(const FigureStyle& style = {});

// The benchmark's figure: `width` x `height` with `segments` line segments (as
// 100-segment random walks, translucent) and `labels` text labels.
Scene stress_figure(std::shared_ptr<const Font> font, int segments = 10000, int labels = 200, int width = 1024,
                    int height = 768, uint64_t seed = 1);

}  // namespace slgp::render
