#include "slgp/engine/language/route_episodes.h"

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::language {
namespace {

namespace cd = colordoor;
constexpr uint64_t kRouteEpisodeSalt = 0x726F757465ull;

std::string route_label(int route) { return cd::route_short_label(route); }

}  // namespace

std::vector<RouteEpisode> route_episodes(Aligner& aligner, int per_route, uint64_t seed) {
  if (per_route < 1) throw Error(fmt::format("--per-route must be positive (got {})", per_route));
  const std::optional<Corpus> corpus = corpus_of(aligner);
  if (!corpus) throw Error("the aligner checkpoint carries no corpus; retrain it with `slgp train-lang`");
  std::vector<const Template*> heldout;
  for (const Template& t : corpus->templates) {
    if (t.split == Split::kHeldOut && !t.one_door) heldout.push_back(&t);
  }
  if (heldout.empty()) throw Error("the aligner's corpus has no held-out two-door template");
  const NoiseConfig noise;  // the held-out set's noise, typos included
  std::vector<RouteEpisode> episodes;
  for (int route = 0; route < cd::kNumRoutes; ++route) {
    for (int k = 0; k < per_route; ++k) {
      const uint64_t i = static_cast<uint64_t>(route * per_route + k);
      Rng rng = Rng::stream(seed ^ kRouteEpisodeSalt, i);
      RouteEpisode e;
      e.spec.start = {rng.uniform(cd::kStartRegion.x_min, cd::kStartRegion.x_max),
                      rng.uniform(cd::kStartRegion.y_min, cd::kStartRegion.y_max), 0.0f, 0.0f};
      e.spec.goal_x = rng.uniform(cd::kGoalRegion.x_min, cd::kGoalRegion.x_max);
      e.spec.goal_y = rng.uniform(cd::kGoalRegion.y_min, cd::kGoalRegion.y_max);
      e.spec.instructed_route = route;
      const Template& t = *heldout[rng.uniform_int(heldout.size())];
      const Instruction in = realize(t, route / 3, route % 3, *corpus, noise, aligner.encoder().lexicon(), rng);
      e.instruction = in.text;
      e.template_id = t.id;
      const Match m = aligner.match(in.text);
      if (!m.accepted || m.routes.size() != 1 || m.routes.front() != route) {
        throw Error(
            fmt::format("the aligner does not match the held-out instruction '{}' to route {} ({}); "
                        "retrain it with `slgp train-lang`",
                        in.text, route, m.accepted ? fmt::format("got route {}", m.routes.front()) : m.reason));
      }
      e.spec.lateral_targets = m.lateral_targets;
      episodes.push_back(std::move(e));
    }
  }
  return episodes;
}

std::vector<planner::EpisodeSpec> specs_for_method(const std::vector<RouteEpisode>& episodes, bool uses_language) {
  std::vector<planner::EpisodeSpec> specs;
  for (const RouteEpisode& e : episodes) {
    planner::EpisodeSpec s = e.spec;
    if (!uses_language) s.lateral_targets.reset();
    specs.push_back(s);
  }
  return specs;
}

RouteConfusion route_confusion(const std::vector<planner::EpisodeResult>& results) {
  RouteConfusion confusion{};
  for (const planner::EpisodeResult& r : results) {
    if (r.instructed_route < 0 || r.instructed_route >= cd::kNumRoutes) continue;
    const int taken = r.route >= 0 && r.route < cd::kNumRoutes ? r.route : cd::kNumRoutes;
    ++confusion[static_cast<size_t>(r.instructed_route)][static_cast<size_t>(taken)];
  }
  return confusion;
}

nlohmann::json to_json(const RouteConfusion& confusion) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : confusion) rows.push_back(row);
  return {{"rows", "instructed route 0..8"},
          {"columns", "route taken 0..8, then 'none' (a wall not crossed upward)"},
          {"counts", rows}};
}

std::string format_confusion(const RouteConfusion& confusion) {
  std::string out = fmt::format("{:<12}", "instr\\taken");
  for (int c = 0; c < cd::kNumRoutes; ++c) out += fmt::format(" {:>4}", route_label(c).substr(2));
  out += fmt::format(" {:>4}\n", "none");
  for (int r = 0; r < cd::kNumRoutes; ++r) {
    out += fmt::format("{:<12}", route_label(r));
    for (int c = 0; c <= cd::kNumRoutes; ++c) {
      const int n = confusion[static_cast<size_t>(r)][static_cast<size_t>(c)];
      out += n == 0 ? fmt::format(" {:>4}", ".") : fmt::format(" {:>4}", n);
    }
    out += "\n";
  }
  return out;
}

}  // namespace slgp::language
