// The explorer's figures (see explorer_figures.h), from the session's state.
#include "explorer/explorer_figures.h"

#include <fmt/format.h>

#include "explorer/explorer_session.h"
#include "slgp/engine/error.h"
#include "slgp/render/figures.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::explorer {
namespace {

std::vector<render::Point> to_points(const std::vector<maze::State>& states) {
  std::vector<render::Point> points;
  points.reserve(states.size());
  for (const auto& s : states) points.push_back({s.x, s.y});
  return points;
}

std::string param_or_dash(const planner::ParamTable& table, const char* name) {
  return table.find(name) ? table.get(name) : std::string("-");
}

std::string session_title(const ExplorerSession& s) {
  return s.instruction().empty() ? s.method() : fmt::format("{}: \"{}\"", s.method(), s.instruction());
}

render::Scene maze_scene(const ExplorerSession& s, bool rollouts) {
  render::MazeFigureData data;
  data.title = session_title(s);
  data.executed_path = to_points(s.executed_path());
  data.start = render::Point{s.start().x, s.start().y};
  data.goal = render::Point{s.goal_x(), s.goal_y()};
  data.agent = render::Point{s.state().x, s.state().y};
  data.show_regions = true;
  data.maze = &s.maze();
  const planner::IterationReport* r = s.last_report();
  if (rollouts && !r) throw Error("no CEM iteration yet to draw: `step` first");
  if (r) {
    const FramePicture picture = picture_of(*r, s.best_plan());
    data.best_plan = picture.plan;
    data.elite_mean = picture.elite_mean;
    if (rollouts) {
      data.samples = picture.samples;
      data.elites = picture.elites;
    }
  }
  return render::maze_figure(data);
}

render::Scene confusion_scene(const ExplorerSession& s) {
  render::ConfusionMatrixData data;
  data.title = "route taken per instructed route (this session's episodes)";
  const int routes = s.maze().route_count();
  data.counts.assign(static_cast<size_t>(routes), std::vector<int>(static_cast<size_t>(routes) + 1, 0));
  int counted = 0;
  for (const auto& e : s.episodes()) {
    if (e.instructed_route < 0) continue;
    ++counted;
    ++data.counts[static_cast<size_t>(e.instructed_route)][static_cast<size_t>(e.route >= 0 ? e.route : routes)];
  }
  if (counted == 0) {
    throw Error("no finished episode with a whole-route instruction yet: type one, `play`, then export again");
  }
  for (int r = 0; r < routes; ++r) {
    const std::string label = s.maze().route_short_label(r);
    data.row_labels.push_back(label);
    data.column_labels.push_back(label);
  }
  data.column_labels.push_back("none");
  return render::confusion_matrix_figure(data);
}

render::Scene safe_mass_scene(const ExplorerSession& s) {
  const std::vector<double>& history = s.safe_mass_history();
  if (history.empty()) throw Error("no CEM iteration yet: `step` or `plan` first");
  render::LinePlotData data;
  data.title = fmt::format("safe mass per CEM iteration ({}, N {}, tau {})", s.method(),
                           param_or_dash(s.params(), "samples"), param_or_dash(s.params(), "tau"));
  data.x_label = "iteration";
  data.y_label = "safe mass";
  render::LineSeries series;
  series.name = s.method();
  series.markers = true;
  for (size_t i = 0; i < history.size(); ++i) {
    series.x.push_back(static_cast<double>(i + 1));
    series.y.push_back(history[i]);
  }
  data.series.push_back(series);
  data.y_range = render::Range{0.0, 1.0};
  if (s.params().find("alpha")) {
    const double alpha = std::stod(s.params().get("alpha"));
    if (alpha > 0) {
      // Iteration 1 samples the prior N(0, I): its safe mass estimates p_min.
      data.reference_lines.push_back(
          {alpha * history.front(), true, fmt::format("alpha*p_min = {:.3f}", alpha * history.front())});
    }
  }
  return render::line_plot_figure(data);
}

render::Scene compare_scene(const ExplorerSession& s) {
  const auto& c = s.comparison();
  if (!c) throw Error("no comparison yet: `compare METHOD [METHOD...]` first");
  render::MazeFigureData data;
  data.title = c->instruction.empty() ? "compare: the same episode, seed " + std::to_string(c->seed)
                                      : fmt::format("compare: \"{}\", seed {}", c->instruction, c->seed);
  data.maze = &s.maze();
  data.start = render::Point{c->episode.start.x, c->episode.start.y};
  data.goal = render::Point{c->episode.goal_x, c->episode.goal_y};
  data.show_regions = true;
  std::string caption;
  for (size_t k = 0; k < c->runs.size(); ++k) {
    const planner::EpisodeResult& r = c->runs[k].result;
    data.compared.push_back({fmt::format("{} {}", k + 1, c->runs[k].method), to_points(r.path),
                             render::series_color(static_cast<int>(k))});
    caption += fmt::format("{}{} {} {} steps, wall {:.0f}%", caption.empty() ? "" : "; ", k + 1,
                           r.success ? "reached in" : "failed after", r.steps, 100 * r.wall_contact);
  }
  data.caption = caption;
  return render::maze_figure(data);
}

}  // namespace

std::vector<std::string> export_kinds() { return {"maze", "rollouts", "confusion", "safemass", "compare", "animation"}; }

render::Scene session_figure(const ExplorerSession& s, const std::string& kind) {
  if (kind == "maze" || kind == "rollouts") return maze_scene(s, kind == "rollouts");
  if (kind == "confusion") return confusion_scene(s);
  if (kind == "safemass") return safe_mass_scene(s);
  if (kind == "compare") return compare_scene(s);
  throw Error(fmt::format("no figure '{}'", kind));
}

EpisodeFilm session_film(const ExplorerSession& s) {
  EpisodeFilm film;
  film.maze = &s.maze();
  film.title = session_title(s);
  film.start = {s.start().x, s.start().y};
  film.goal = {s.goal_x(), s.goal_y()};
  film.path = to_points(s.executed_path());
  for (const StepRecord& step : s.step_records()) film.steps.push_back(step.picture);
  return film;
}

FigureExporter::FigureExporter(std::string egl_platform) : platform_(std::move(egl_platform)) {}
FigureExporter::~FigureExporter() = default;

render::Renderer& FigureExporter::renderer() {
  if (!renderer_) {
    render::RendererOptions options;
    options.platform = platform_;
    renderer_ = std::make_unique<render::Renderer>(options);
  }
  return *renderer_;
}

}  // namespace slgp::explorer
