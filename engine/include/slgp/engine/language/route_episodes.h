// Route-specific evaluation episodes (paper §6.1, Table 2's SLGP_lang row,
// Figure 4): for each route of the aligner's maze, episodes whose instruction is drawn
// from the held-out templates, matched by the aligner to lateral targets,
// with start and goal drawn from the seed; and the route confusion matrix of
// their results. Methods that do not follow instructions get the same
// episodes without the targets (the instructed route is still recorded).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/route_constraints.h"
#include "slgp/engine/planner/episode.h"

namespace slgp::language {

struct RouteEpisode {
  planner::EpisodeSpec spec;  // with lateral_targets and instructed_route set
  std::string instruction;
  int template_id = -1;
  std::string refusal;  // why the aligner did not match the instruction to its route (spec.instruction_refused)
  std::vector<int> allowed_routes;  // constraint episodes: the instruction's set (the route followed is instructed_route)
};

// per_route episodes for each route of the aligner's maze, route-major
// (episode i = route i / per_route). Episode i draws its start, goal and
// instruction from Rng::stream(seed, i), the same for every method. An
// instruction the aligner refuses or reads as another route marks the episode
// (spec.instruction_refused, `refusal`): it fails for the instruction-following
// methods and runs as usual for the others. Throws slgp::Error when the aligner
// has no corpus or the corpus has no held-out whole-route template for the maze.
std::vector<RouteEpisode> route_episodes(Aligner& aligner, int per_route, uint64_t seed);

// `count` episodes with held-out constraint instructions (route_constraints.h:
// "avoid the red door", "the left door then ..."), each drawn with its start
// and goal from Rng::stream(seed, i): the instruction matched from the start
// towards the goal, instructed_route the route of its set the matcher chose,
// allowed_routes the set. An instruction whose set the matcher gets wrong
// marks the episode refused (counted as failed for the instruction followers).
std::vector<RouteEpisode> constraint_episodes(Aligner& aligner, int count, uint64_t seed);

// Of finished episodes, those whose route lies outside their instruction's
// set: each crossed a door the instruction forbids (or left its set).
int forbidden_crossings(const std::vector<RouteEpisode>& episodes, const std::vector<planner::EpisodeResult>& results);

// The specs as a method sees them: with lateral targets when it follows
// instructions, without them otherwise.
std::vector<planner::EpisodeSpec> specs_for_method(const std::vector<RouteEpisode>& episodes, bool uses_language);

// confusion[instructed][taken], routes × (routes + 1); the last column counts
// episodes that did not cross every wall upward (no route). Episodes without
// an instructed route are skipped.
using RouteConfusion = std::vector<std::vector<int>>;
RouteConfusion route_confusion(const std::vector<planner::EpisodeResult>& results, int routes);
nlohmann::json to_json(const RouteConfusion& confusion);
// A fixed-width text table with route labels ("0 gg" .. "8 rr" on ColorDoor) and a "none" column.
std::string format_confusion(const RouteConfusion& confusion, const maze::Maze& maze);

}  // namespace slgp::language
