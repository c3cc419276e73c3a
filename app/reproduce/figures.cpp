// Scenes of the reproduction figures and their rendering.
#include "figures.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include <fmt/format.h>

#include "json_files.h"
#include "slgp/engine/paper_numbers.h"
#include "seed_folder.h"
#include "profile.h"
#include "slgp/engine/error.h"
#include "slgp/render/figures.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::app::reproduce {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;
using render::Point;
using render::Rect;


json load_or_null(const std::string& path) { return fs::exists(path) ? read_json_file(path) : json(nullptr); }

double mean_of(const json& stat) { return stat.is_object() ? stat.value("mean", 0.0) : 0.0; }
double std_of(const json& stat) { return stat.is_object() ? stat.value("std", 0.0) : 0.0; }



const json* find_method(const json& evaluation, const std::string& method) {
  if (evaluation.is_null() || !evaluation.contains("methods")) return nullptr;
  for (const json& m : evaluation["methods"]) {
    if (m.value("method", "") == method) return &m;
  }
  return nullptr;
}

render::Scene new_scene(int width, int height, const render::FigureStyle& style) {
  return render::Scene(width, height, style.background, style.font);
}

// "τ = 0.407".
std::string paper_tau_label() { return fmt::format("τ = {:g}", paper::kThreshold); }

// Figure 2: FSR on random-policy and on planner data, at the paper's τ and at τ*.
render::Scene figure2(const json& report, const render::FigureStyle& style) {
  const json& rows = report["tables"]["table1_selection_bias"]["rows"];
  auto row = [&](size_t i) -> const json& { return rows.at(i)["ours"]; };
  render::BarChartData d;
  d.title = "Figure 2: selection bias in safety calibration";
  d.y_label = "false-safe rate P[unsafe | accepted] (%)";
  d.categories = {"random policy", "planner (held out)"};
  d.series.push_back({.name = "ours, " + paper_tau_label(),
                      .values = {100 * mean_of(row(0)), 100 * mean_of(row(1))},
                      .errors = {100 * std_of(row(0)), 100 * std_of(row(1))}});
  d.series.push_back({.name = "ours, calibrated τ*",
                      .values = {100 * mean_of(row(7)), 100 * mean_of(row(5))},
                      .errors = {100 * std_of(row(7)), 100 * std_of(row(5))}});
  d.series.push_back({.name = "paper, " + paper_tau_label(), .values = {100 * paper::kTable1RandomFsr, 100 * paper::kTable1PlannerFsr}});
  d.reference_lines.push_back({.value = 100 * paper::kTargetFsr, .label = fmt::format("target {:g}%", 100 * paper::kTargetFsr)});
  d.value_decimals = 2;
  d.value_suffix = "%";
  return render::bar_chart_figure(d, {.style = style});
}

// Figure 3: safe mass per iteration, α = 0 and α = 0.2 (moment-matched and exact mixture), mean over
// seeds with a min–max band.
render::Scene figure3(const std::vector<json>& safemass, const render::FigureStyle& style) {
  render::LinePlotData d;
  d.title = "Figure 3: safe mass per CEM iteration";
  d.x_label = "CEM iteration";
  d.y_label = "safe mass (fraction of samples with min c ≥ τ)";
  double bound_sum = 0;
  int bound_count = 0;
  struct Curve {
    double alpha;
    const char* update;
    const char* name;
    render::Rgba color;
  };
  const Curve kinds[] = {{0.0, "none", "α = 0 (no mixture)", render::palette::kRedDoor},
                         {0.2, "moment_matching", "α = 0.2, moment-matched Gaussian (SPEC)", render::palette::kGreenDoor},
                         {0.2, "exact_mixture", "α = 0.2, exact mixture", render::palette::kBlueDoor}};
  for (const Curve& kind : kinds) {
    const double alpha = kind.alpha;
    std::vector<std::vector<double>> curves;
    for (const json& s : safemass) {
      for (const json& r : s["runs"]) {
        if (std::fabs(r.value("alpha", -1.0) - alpha) > 1e-9 || r.value("update", "") != kind.update) continue;
        curves.push_back(r["safe_mass"].get<std::vector<double>>());
        if (alpha > 0 && kind.update == std::string("moment_matching")) {
          bound_sum += r.value("bound", 0.0);
          ++bound_count;
        }
      }
    }
    if (curves.empty()) continue;
    size_t length = curves.front().size();
    for (const auto& c : curves) length = std::min(length, c.size());
    render::LineSeries line;
    line.name = kind.name;
    line.color = kind.color;
    for (size_t t = 0; t < length; ++t) {
      double sum = 0, lo = 1e9, hi = -1e9;
      for (const auto& c : curves) {
        sum += c[t];
        lo = std::min(lo, c[t]);
        hi = std::max(hi, c[t]);
      }
      line.x.push_back(static_cast<double>(t + 1));
      line.y.push_back(sum / curves.size());
      line.band_low.push_back(lo);
      line.band_high.push_back(hi);
    }
    d.series.push_back(line);
  }
  if (bound_count > 0) {
    d.reference_lines.push_back({.value = bound_sum / bound_count,
                                 .label = fmt::format("α·p_min = {:.3f} (ours)", bound_sum / bound_count)});
  }
  d.reference_lines.push_back({.value = paper::kFigure3Bound,
                               .label = "paper's α·p_min = 0.06",
                               .color = render::palette::kSeries[7]});
  d.y_range = render::Range{0, 1};
  return render::line_plot_figure(d, {.style = style});
}

// Figure 4: route confusion matrices of cem, slgp and slgp_lang, summed over seeds.
render::Scene figure4(const std::vector<json>& routes, const maze::Maze& maze, const render::FigureStyle& style) {
  const int routes_count = maze.route_count();
  const std::vector<std::pair<std::string, std::string>> methods = {
      {"cem", "CEM"}, {"slgp", "SLGP (no language)"}, {"slgp_lang", "SLGP_lang"}};
  const int w = render::kConfusionFigureWidth, h = render::kConfusionFigureHeight;
  render::Scene scene = new_scene(w * 3, h + 40, style);
  scene.add_text("Figure 4: route confusion matrices (instructed route × route taken, all seeds)",
                 {static_cast<float>(w * 3) / 2, 28}, style.title_size, render::palette::kInk, render::HAlign::kCenter);
  for (size_t k = 0; k < methods.size(); ++k) {
    render::ConfusionMatrixData d;
    d.title = methods[k].second;
    d.counts.assign(static_cast<size_t>(routes_count), std::vector<int>(static_cast<size_t>(routes_count) + 1, 0));
    int total = 0, correct = 0;
    for (const json& r : routes) {
      const json* m = find_method(r, methods[k].first);
      if (!m || !m->contains("confusion")) continue;
      const json& counts = (*m)["confusion"]["counts"];
      for (int i = 0; i < routes_count && i < static_cast<int>(counts.size()); ++i) {
        for (int j = 0; j <= routes_count && j < static_cast<int>(counts[i].size()); ++j) {
          const int c = counts[i][j].get<int>();
          d.counts[i][j] += c;
          total += c;
          if (i == j) correct += c;
        }
      }
    }
    if (total > 0) d.title += fmt::format(" — route accuracy {:.0f}%", 100.0 * correct / total);
    for (int i = 0; i < routes_count; ++i) d.row_labels.push_back(maze.route_short_label(i));
    d.column_labels = d.row_labels;
    d.column_labels.push_back("none");
    render::draw_confusion_matrix(scene, Rect{static_cast<float>(w * k), 40, static_cast<float>(w),
                                              static_cast<float>(h)},
                                  d, style);
  }
  return scene;
}

// Figure 5: success, wall contact and route accuracy per method (ours ± std and the paper's).
render::Scene figure5(const json& report, const render::FigureStyle& style) {
  const json& rows = report["tables"]["table2_methods"]["rows"];
  const int w = render::kBarChartWidth, h = render::kBarChartHeight;
  render::Scene scene = new_scene(w * 3, h + 40, style);
  scene.add_text("Figure 5: results summary (ours: mean ± std over seeds)", {static_cast<float>(w * 3) / 2, 28},
                 style.title_size, render::palette::kInk, render::HAlign::kCenter);
  const std::vector<std::pair<std::string, std::string>> panels = {
      {"success_rate", "success rate (%)"}, {"wall_contact", "wall contact (%)"}, {"route_accuracy", "route accuracy (%)"}};
  for (size_t k = 0; k < panels.size(); ++k) {
    render::BarChartData d;
    d.title = panels[k].second;
    d.y_label = "%";
    render::BarSeries ours{.name = "ours"}, paper_series{.name = "paper"};
    int index = 0;
    for (const json& r : rows) {
      const json& cell = r[panels[k].first];
      d.categories.push_back(r.value("method", "?"));
      ours.values.push_back(100 * mean_of(cell["ours"]));
      ours.errors.push_back(100 * std_of(cell["ours"]));
      paper_series.values.push_back(cell["paper"].is_number() ? 100 * cell["paper"].get<double>() : 0.0);
      if (r.value("method", "") == "slgp_lang") {
        ours.hatched.push_back(index);
        paper_series.hatched.push_back(index);
      }
      ++index;
    }
    d.series = {ours, paper_series};
    d.value_decimals = 0;
    d.value_labels = false;
    d.y_range = render::Range{0, 100};
    if (panels[k].first == "route_accuracy") d.reference_lines.push_back({.value = 100.0 / 9, .label = "chance 11%"});
    render::draw_bar_chart(scene, Rect{static_cast<float>(w * k), 40, static_cast<float>(w), static_cast<float>(h)}, d,
                           style);
  }
  return scene;
}

// Figure 6: success against wall contact, the ideal region shaded.
render::Scene figure6(const json& report, const render::FigureStyle& style) {
  render::ScatterData d;
  d.title = "Figure 6: safety–performance trade-off";
  d.x_label = "wall contact (%)";
  d.y_label = "success rate (%)";
  d.regions.push_back({.x = {0, 20}, .y = {90, 105}, .label = "ideal region"});
  int index = 0;
  for (const json& r : report["tables"]["table2_methods"]["rows"]) {
    const std::string method = r.value("method", "?");
    const json& s = r["success_rate"];
    const json& w = r["wall_contact"];
    if (s["ours"].is_object() && w["ours"].is_object()) {
      d.points.push_back({.x = 100 * mean_of(w["ours"]),
                          .y = 100 * mean_of(s["ours"]),
                          .label = method,
                          .color = render::series_color(index),
                          .shape = method == "slgp_lang" ? render::MarkerShape::kStar : render::MarkerShape::kCircle,
                          .size = method == "slgp_lang" ? 18.0f : 12.0f});
    }
    if (s["paper"].is_number() && w["paper"].is_number()) {
      d.points.push_back({.x = 100 * w["paper"].get<double>(),
                          .y = 100 * s["paper"].get<double>(),
                          .label = method + " (paper)",
                          .color = render::series_color(index).with_alpha(0.5f),
                          .shape = render::MarkerShape::kCross,
                          .size = 10});
    }
    ++index;
  }
  d.x_range = render::Range{0, 100};
  d.y_range = render::Range{0, 105};
  return render::scatter_figure(d, {.style = style});
}

// Figure 7: route accuracy and violation rate over c_w × λ_ℓ.
render::Scene figure7(const std::vector<std::map<std::string, json>>& ablations, const Profile& profile,
                      const render::FigureStyle& style) {
  const int w = render::kHeatmapFigureWidth, h = render::kHeatmapFigureHeight;
  render::Scene scene = new_scene(w * 2, h + 40, style);
  scene.add_text("Figure 7: ablation over constraint weight c_w × language weight λ_ℓ (slgp_lang, mean over seeds)",
                 {static_cast<float>(w), 28}, style.title_size, render::palette::kInk, render::HAlign::kCenter);
  const auto& ws = profile.figure7_safety_weights;
  const auto& ls = profile.figure7_language_weights;
  for (int panel = 0; panel < 2; ++panel) {
    render::HeatmapData d;
    d.title = panel == 0 ? "route accuracy" : "violation rate (wall contact)";
    d.row_title = "c_w";
    d.column_title = "λ_ℓ";
    d.value_suffix = "%";
    d.decimals = 0;
    d.color_map = panel == 0 ? render::ColorMap::kBlues : render::ColorMap::kReds;
    d.value_range = render::Range{0, 100};
    for (double wv : ws) d.row_labels.push_back(fmt::format("{:g}", wv));
    for (double lv : ls) d.column_labels.push_back(fmt::format("{:g}", lv));
    for (size_t i = 0; i < ws.size(); ++i) {
      std::vector<double> row;
      for (size_t j = 0; j < ls.size(); ++j) {
        AblationCell cell = profile.base_cell();
        cell.safety_weight = ws[i];
        cell.language_weight = ls[j];
        double sum = 0;
        int count = 0;
        for (const auto& cells : ablations) {
          const auto c = cells.find(cell.key());
          const json* m = c == cells.end() ? nullptr : find_method(c->second, kAblationMethod);
          if (!m) continue;
          const json& v = panel == 0 ? (*m)["route_accuracy"] : (*m)["wall_contact"]["mean"];
          if (v.is_number()) {
            sum += v.get<double>();
            ++count;
          }
        }
        row.push_back(count > 0 ? 100 * sum / count : std::nan(""));
        if (cell.key() == profile.base_cell().key()) d.highlighted.push_back({static_cast<int>(i), static_cast<int>(j)});
      }
      d.values.push_back(row);
    }
    render::draw_heatmap(scene, Rect{static_cast<float>(w * panel), 40, static_cast<float>(w), static_cast<float>(h)},
                         d, style);
  }
  return scene;
}

// A maze per route: the executed paths of slgp_lang for that instruction (first seed).
std::string route_maze_file(int route) { return fmt::format("maze_route_{}.png", route); }

std::vector<FigureScene> route_mazes(const json& routes, const std::string& seed_name, const maze::Maze& maze,
                                     const render::FigureStyle& style) {
  std::vector<FigureScene> out;
  const json* m = find_method(routes, "slgp_lang");
  for (int route = 0; route < maze.route_count(); ++route) {
    render::MazeFigureData d;
    d.maze = &maze;
    d.title = fmt::format("route {} ({}), {}", route, maze.route_colors_text(route, " then "), seed_name);
    d.show_regions = true;
    if (m && routes.contains("episode_specs")) {
      const json& specs = routes["episode_specs"];
      const json& results = (*m)["results"];
      bool first = true;
      for (size_t i = 0; i < results.size() && i < specs.size(); ++i) {
        if (results[i].value("instructed_route", -1) != route || !results[i].contains("path")) continue;
        std::vector<Point> path;
        for (const json& p : results[i]["path"]) path.push_back({p[0].get<float>(), p[1].get<float>()});
        if (first) {
          d.executed_path = path;
          d.start = Point{specs[i]["start"][0].get<float>(), specs[i]["start"][1].get<float>()};
          d.goal = Point{specs[i]["goal"][0].get<float>(), specs[i]["goal"][1].get<float>()};
          if (!path.empty()) d.agent = path.back();
          std::string instruction = specs[i].value("instruction", "");
          if (instruction.size() > 42) instruction = instruction.substr(0, 39) + "...";
          d.title += fmt::format(": \"{}\" → took {}", instruction,
                                 results[i].value("route", -1) >= 0 ? maze.route_short_label(results[i].value("route", -1))
                                                                    : std::string("none"));
          first = false;
        } else {
          d.samples.push_back(path);  // further episodes of the route, drawn faint
        }
      }
    }
    out.push_back({route_maze_file(route), render::maze_figure(d, {.style = style})});
  }
  return out;
}

// The paper's figures, in report order: the file and what draws it. The
// per-route mazes (route_mazes) follow them.
struct FigureEntry {
  const char* file;
  render::Scene (*build)(const FigureInputs& in);
};
constexpr FigureEntry kPaperFigures[] = {
    {"fig2_fsr.png", [](const FigureInputs& in) { return figure2(in.report, in.style); }},
    {"fig3_safe_mass.png", [](const FigureInputs& in) { return figure3(in.safemass, in.style); }},
    {"fig4_route_confusion.png", [](const FigureInputs& in) { return figure4(in.routes, in.maze, in.style); }},
    {"fig5_summary.png", [](const FigureInputs& in) { return figure5(in.report, in.style); }},
    {"fig6_tradeoff.png", [](const FigureInputs& in) { return figure6(in.report, in.style); }},
    {"fig7_ablation_heatmaps.png", [](const FigureInputs& in) { return figure7(in.ablations, in.profile, in.style); }},
};

}  // namespace

std::vector<std::string> figure_files(const maze::Maze& maze) {
  std::vector<std::string> files;
  for (const FigureEntry& f : kPaperFigures) files.emplace_back(f.file);
  for (int r = 0; r < maze.route_count(); ++r) files.push_back(route_maze_file(r));
  return files;
}

FigureInputs figure_inputs(const std::vector<std::string>& seed_dirs, const json& report) {
  FigureInputs in;
  in.report = report;
  in.profile = profile_named(report["profile"].value("name", "full"));
  in.maze = seed_map(seed_dirs.front());
  in.seed_name = fs::path(seed_dirs.front()).filename().string();
  in.style = render::resolved({});
  for (const std::string& dir : seed_dirs) {
    json s = load_or_null(dir + "/eval/safemass.json");
    if (!s.is_null()) in.safemass.push_back(std::move(s));
    json r = load_or_null(dir + "/eval/routes.json");
    if (!r.is_null()) in.routes.push_back(std::move(r));
    std::map<std::string, json>& cells = in.ablations.emplace_back();
    for (const AblationCell& cell : in.profile.figure7_cells()) {
      json c = load_or_null(dir + "/eval/ablations/" + cell.key() + ".json");
      if (!c.is_null()) cells.emplace(cell.key(), std::move(c));
    }
  }
  return in;
}

std::vector<FigureScene> build_figures(const FigureInputs& in) {
  std::vector<FigureScene> figures;
  for (const FigureEntry& f : kPaperFigures) figures.push_back({f.file, f.build(in)});
  const json first_routes = in.routes.empty() ? json(nullptr) : in.routes.front();
  for (FigureScene& f : route_mazes(first_routes, in.seed_name, in.maze, in.style)) figures.push_back(std::move(f));
  return figures;
}

std::vector<FigureScene> build_figures(const std::vector<std::string>& seed_dirs, const json& report) {
  return build_figures(figure_inputs(seed_dirs, report));
}

FiguresWritten render_figures(const std::vector<FigureScene>& figures, const std::string& out_dir) {
  FiguresWritten written;
  try {
    render::Renderer renderer;
    fs::create_directories(out_dir);
    for (const FigureScene& f : figures) {
      const std::string path = (fs::path(out_dir) / f.file).string();
      renderer.render_png(f.scene, path);
      written.files.push_back(path);
    }
  } catch (const Error& e) {
    written.error = e.what();
  }
  return written;
}

}  // namespace slgp::app::reproduce
