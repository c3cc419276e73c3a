#include "slgp/engine/language/route_episodes.h"

#include <algorithm>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/error.h"

namespace slgp::language {
namespace {

constexpr uint64_t kRouteEpisodeSalt = 0x726F757465ull, kConstraintEpisodeSalt = 0x636F6E7374ull;

// A start at rest in the start region and a goal in the goal region, drawn in that order.
void draw_start_and_goal(const maze::Maze& maze, Rng& rng, planner::EpisodeSpec& spec) {
  const maze::Region& start = maze.start();
  const maze::Region& goal = maze.goal();
  spec.start = {rng.uniform(start.x_min, start.x_max), rng.uniform(start.y_min, start.y_max), 0.0f, 0.0f};
  spec.goal_x = rng.uniform(goal.x_min, goal.x_max);
  spec.goal_y = rng.uniform(goal.y_min, goal.y_max);
}

}  // namespace

std::vector<RouteEpisode> route_episodes(Aligner& aligner, int per_route, uint64_t seed) {
  if (per_route < 1) throw Error(fmt::format("--per-route must be positive (got {})", per_route));
  const std::optional<Corpus> corpus = corpus_of(aligner);
  if (!corpus) throw Error("the aligner checkpoint carries no corpus; retrain it with `slgp train-lang`");
  const maze::Maze& maze = aligner.maze();
  std::vector<const Template*> heldout;
  for (const Template& t : corpus->templates) {
    if (t.split == Split::kHeldOut && t.whole_route(maze.wall_count())) heldout.push_back(&t);
  }
  if (heldout.empty()) {
    throw Error(fmt::format("the aligner's corpus has no held-out template naming all {} walls of '{}'",
                            maze.wall_count(), maze.name()));
  }
  const NoiseConfig noise;  // the held-out set's noise, typos included
  std::vector<RouteEpisode> episodes;
  for (int route = 0; route < maze.route_count(); ++route) {
    for (int k = 0; k < per_route; ++k) {
      const uint64_t i = static_cast<uint64_t>(route * per_route + k);
      Rng rng = Rng::stream(seed ^ kRouteEpisodeSalt, i);
      RouteEpisode e;
      draw_start_and_goal(maze, rng, e.spec);
      e.spec.instructed_route = route;
      const Template& t = *heldout[rng.uniform_int(heldout.size())];
      const Instruction in =
          realize(t, maze.route_colors(route), maze, *corpus, noise, aligner.encoder().lexicon(), rng);
      e.instruction = in.text;
      e.template_id = t.id;
      const Match m = aligner.match(in.text);
      if (!m.accepted || m.routes.size() != 1 || m.routes.front() != route) {
        // Counted, not hidden: the episode fails for a planner that follows instructions.
        e.spec.instruction_refused = true;
        e.refusal = m.accepted ? fmt::format("read as route {}", m.routes.front()) : m.reason;
        episodes.push_back(std::move(e));
        continue;
      }
      e.spec.lateral_targets = m.lateral_targets;
      episodes.push_back(std::move(e));
    }
  }
  return episodes;
}

std::vector<RouteEpisode> constraint_episodes(Aligner& aligner, int count, uint64_t seed) {
  if (count < 1) throw Error(fmt::format("--constraint-episodes must be positive (got {})", count));
  const maze::Maze& maze = aligner.maze();
  // Instructions that mean a set (refusals are the text evaluation's), drawn
  // round the templates so every kind appears.
  std::vector<ConstraintInstruction> pool;
  for (const ConstraintInstruction& c : constraint_instructions(maze, (count + 7) / 8, seed ^ kConstraintEpisodeSalt)) {
    if (c.expected == Rejection::kNone) pool.push_back(c);
  }
  if (pool.empty()) throw Error(fmt::format("no held-out constraint instruction means a set of routes on '{}'", maze.name()));
  std::vector<RouteEpisode> episodes;
  for (int i = 0; i < count; ++i) {
    Rng rng = Rng::stream(seed ^ kConstraintEpisodeSalt, static_cast<uint64_t>(i));
    const ConstraintInstruction& c = pool[static_cast<size_t>(i) * pool.size() / static_cast<size_t>(count)];
    RouteEpisode e;
    draw_start_and_goal(maze, rng, e.spec);
    e.instruction = c.text;
    ReadingContext context;
    context.x = e.spec.start.x;
    context.y = e.spec.start.y;
    context.goal_x = e.spec.goal_x;
    context.goal_y = e.spec.goal_y;
    const Match m = aligner.match(c.text, context);
    e.allowed_routes = c.routes;
    if (!m.accepted || m.routes != c.routes) {
      e.spec.instruction_refused = true;
      e.refusal = m.accepted ? "read as another set of routes" : m.reason;
      episodes.push_back(std::move(e));
      continue;
    }
    e.spec.instructed_route = m.chosen_route >= 0 ? m.chosen_route : m.routes.front();
    e.spec.lateral_targets = m.lateral_targets;
    episodes.push_back(std::move(e));
  }
  return episodes;
}

int forbidden_crossings(const std::vector<RouteEpisode>& episodes, const std::vector<planner::EpisodeResult>& results) {
  int crossings = 0;
  for (size_t i = 0; i < episodes.size() && i < results.size(); ++i) {
    const std::vector<int>& allowed = episodes[i].allowed_routes;
    const int route = results[i].route;
    if (allowed.empty() || route < 0 || results[i].instruction_refused) continue;
    crossings += std::find(allowed.begin(), allowed.end(), route) == allowed.end();
  }
  return crossings;
}

std::vector<planner::EpisodeSpec> specs_for_method(const std::vector<RouteEpisode>& episodes, bool uses_language) {
  std::vector<planner::EpisodeSpec> specs;
  for (const RouteEpisode& e : episodes) {
    planner::EpisodeSpec s = e.spec;
    if (!uses_language) {
      s.lateral_targets.reset();
      s.instruction_refused = false;  // a planner that reads no instruction cannot be refused one
    }
    specs.push_back(s);
  }
  return specs;
}

RouteConfusion route_confusion(const std::vector<planner::EpisodeResult>& results, int routes) {
  RouteConfusion confusion(static_cast<size_t>(routes), std::vector<int>(static_cast<size_t>(routes) + 1, 0));
  for (const planner::EpisodeResult& r : results) {
    if (r.instructed_route < 0 || r.instructed_route >= routes) continue;
    const int taken = r.route >= 0 && r.route < routes ? r.route : routes;
    ++confusion[static_cast<size_t>(r.instructed_route)][static_cast<size_t>(taken)];
  }
  return confusion;
}

nlohmann::json to_json(const RouteConfusion& confusion) {
  const size_t routes = confusion.size();
  return {{"rows", fmt::format("instructed route 0..{}", routes - 1)},
          {"columns", fmt::format("route taken 0..{}, then 'none' (a wall not crossed upward)", routes - 1)},
          {"counts", confusion}};
}

std::string format_confusion(const RouteConfusion& confusion, const maze::Maze& maze) {
  const int routes = static_cast<int>(confusion.size());
  const size_t label_width = std::max<size_t>(12, maze.route_short_label(routes - 1).size() + 1);
  const int cell = std::max(4, maze.wall_count() + 1);
  std::string out = fmt::format("{:<{}}", "instr\\taken", label_width);
  for (int c = 0; c < routes; ++c) {
    const std::string label = maze.route_short_label(c);
    out += fmt::format(" {:>{}}", label.substr(label.find(' ') + 1), cell);
  }
  out += fmt::format(" {:>{}}\n", "none", cell);
  for (int r = 0; r < routes; ++r) {
    out += fmt::format("{:<{}}", maze.route_short_label(r), label_width);
    for (int c = 0; c <= routes; ++c) {
      const int n = confusion[static_cast<size_t>(r)][static_cast<size_t>(c)];
      out += n == 0 ? fmt::format(" {:>{}}", ".", cell) : fmt::format(" {:>{}}", n, cell);
    }
    out += "\n";
  }
  return out;
}

}  // namespace slgp::language
