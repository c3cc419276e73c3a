// Instructions as sets of routes (language/route_constraints.h) on the
// bundled ColorDoor aligner: forbidden doors and colours, repetition, doors by
// place and by distance, their combinations with the aligner's colour
// clauses, typos inside constraints, refusals of contradictions and empty
// sets, and plain instructions still read by the aligner alone.
//
// ColorDoor's doors, left to right: wall A green (x 3.5), blue (9.5), red
// (15.5); wall B red (3.5), green (9.5), blue (15.5). Route id = 3 · colour(A)
// + colour(B) with green 0, blue 1, red 2.
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/route_constraints.h"
#include "slgp/render/assets.h"

namespace slgp::language {
namespace {

Aligner& bundled() {
  static Aligner aligner = Aligner::load_file(render::find_asset("models/lang/aligner.ckpt").string());
  return aligner;
}

constexpr int kGreen = 0, kBlue = 1, kRed = 2;
int route(int a, int b) { return 3 * a + b; }

// Every route whose doors satisfy `keep`.
template <typename Keep>
std::vector<int> routes_where(Keep&& keep) {
  std::vector<int> out;
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      if (keep(a, b)) out.push_back(route(a, b));
    }
  }
  return out;
}

struct SetCase {
  std::string text;
  std::vector<int> routes;
};

TEST(RouteConstraints, TheIssuesInstructionsMeanTheirSets) {
  const std::vector<SetCase> cases = {
      {"avoid the red door, go through the blue door then the green door", {route(kBlue, kGreen)}},
      {"don't use the red door", routes_where([](int a, int b) { return a != kRed && b != kRed; })},
      {"go through any door except red", routes_where([](int a, int b) { return a != kRed && b != kRed; })},
      {"pass green twice", {route(kGreen, kGreen)}},
      {"go through the same door twice, the red one", {route(kRed, kRed)}},
      {"go through the door nearest to you, then the red door", {route(kBlue, kRed)}},  // the start is below blue
      {"not blue first", routes_where([](int a, int) { return a != kBlue; })},
      {"anything but green", routes_where([](int a, int b) { return a != kGreen && b != kGreen; })},
      {"the left door then the middle door", {route(kGreen, kGreen)}},
      {"the right door", routes_where([](int a, int) { return a == kRed; })},
      {"take the left door of the second wall", routes_where([](int, int b) { return b == kRed; })},
      {"the same colour both times", routes_where([](int a, int b) { return a == b; })},
      {"two different colours", routes_where([](int a, int b) { return a != b; })},
      {"red or blue first, then green", {route(kBlue, kGreen), route(kRed, kGreen)}},
      {"avoid red and blue", {route(kGreen, kGreen)}},
      {"do not take the green, the blue or the red door at the second wall", {}},  // refused below
      {"never the red door at the first wall, and the blue door second",
       routes_where([](int a, int b) { return a != kRed && b == kBlue; })},
      {"avoid the rde door", routes_where([](int a, int b) { return a != kRed && b != kRed; })},  // a typo
      {"first, take the red door; after that, any door but the green one",
       routes_where([](int a, int b) { return a == kRed && b != kGreen; })},
  };
  for (const SetCase& c : cases) {
    const Match m = bundled().match(c.text);
    if (c.routes.empty()) {
      EXPECT_FALSE(m.accepted) << c.text;
      continue;
    }
    ASSERT_TRUE(m.accepted) << c.text << ": " << m.reason;
    EXPECT_TRUE(m.constrained) << c.text;
    EXPECT_EQ(m.routes, c.routes) << c.text;
    EXPECT_FALSE(m.constraints.empty()) << c.text;
    ASSERT_TRUE(m.lateral_targets) << c.text;
    EXPECT_TRUE(std::find(m.routes.begin(), m.routes.end(), m.chosen_route) != m.routes.end()) << c.text;
  }
}

TEST(RouteConstraints, ContradictionsAndEmptySetsAreRefusedWithTheReason) {
  const std::vector<std::pair<std::string, Rejection>> cases = {
      {"red then red, but avoid red", Rejection::kContradiction},
      {"go through the blue door then the green door, but never the green one", Rejection::kContradiction},
      {"the same colour twice, but two different doors", Rejection::kContradiction},
      {"avoid the green, the blue and the red doors", Rejection::kEmptySet},
      {"do not take the green, the blue or the red door at the second wall", Rejection::kEmptySet},
      {"the middle door of the third wall", Rejection::kNoSuchDoor},
      {"red twice then blue", Rejection::kTooManyDoors},
      {"avoid the purple door", Rejection::kUnknownColor},
  };
  for (const auto& [text, expected] : cases) {
    const Match m = bundled().match(text);
    EXPECT_FALSE(m.accepted) << text;
    EXPECT_EQ(rejection_code(m.rejection), rejection_code(expected)) << text << ": " << m.reason;
    EXPECT_FALSE(m.reason.empty()) << text;
    EXPECT_TRUE(m.routes.empty()) << text;
    EXPECT_FALSE(m.lateral_targets) << text;
  }
}

// The door nearest (or farthest from) the agent depends on where it is.
TEST(RouteConstraints, NearestIsMeasuredFromTheAgent) {
  ReadingContext left;
  left.x = 3.0f;
  EXPECT_EQ(bundled().match("the nearest door, then the blue door", left).routes,
            std::vector<int>{route(kGreen, kBlue)});
  ReadingContext right;
  right.x = 16.0f;
  EXPECT_EQ(bundled().match("the closest door, then the blue door", right).routes,
            std::vector<int>{route(kRed, kBlue)});
  EXPECT_EQ(bundled().match("the farthest door, then the blue door", right).routes,
            std::vector<int>{route(kGreen, kBlue)});
}

// Plain colour instructions never reach the grammar: the same routes and
// lateral targets as the aligner gives them.
TEST(RouteConstraints, PlainInstructionsAreTheAlignersAlone) {
  for (const char* text : {"go through the red door then the green door", "take the blue door after the green one",
                           "red first", "the green door at the second wall"}) {
    const Match m = bundled().match(text);
    EXPECT_FALSE(m.constrained) << text;
    EXPECT_TRUE(m.accepted) << text << ": " << m.reason;
    EXPECT_TRUE(m.constraints.empty()) << text;
  }
  EXPECT_EQ(bundled().match("go through the red door then the green door").routes,
            std::vector<int>{route(kRed, kGreen)});
  EXPECT_EQ(bundled().match("take the blue door after the green one").routes, std::vector<int>{route(kGreen, kBlue)});
}

// A set that fixes wall A and leaves wall B open gives the planner wall A's
// door and no target at B; a set that is not such a product names the chosen
// route's doors at every wall.
TEST(RouteConstraints, LateralTargetsFollowTheSet) {
  const Match first = bundled().match("the right door, then whichever door");
  ASSERT_TRUE(first.accepted) << first.reason;
  ASSERT_TRUE(first.lateral_targets);
  EXPECT_NEAR((*first.lateral_targets)[0], 15.5f, 0.5f);
  EXPECT_TRUE(std::isnan((*first.lateral_targets)[1]));
  const Match avoid = bundled().match("avoid red");
  ASSERT_TRUE(avoid.accepted) << avoid.reason;
  ASSERT_TRUE(avoid.lateral_targets);
  for (const float t : *avoid.lateral_targets) EXPECT_FALSE(std::isnan(t));
  const std::vector<int> chosen_doors = bundled().maze().route_colors(avoid.chosen_route);
  for (const int color : chosen_doors) EXPECT_NE(color, kRed);
}

}  // namespace
}  // namespace slgp::language

namespace slgp::language {
namespace {

// The held-out constraint phrasings (constraint_corpus.cpp; their sets come
// from each template's meaning, not from the grammar): exact sets and the
// refusals of contradictions and empty sets on ColorDoor.
TEST(RouteConstraints, HeldOutConstraintInstructions) {
  const std::vector<ConstraintInstruction> instructions = constraint_instructions(bundled().maze(), 12, 5);
  ASSERT_GT(instructions.size(), 150u);
  const ConstraintMetrics m = evaluate_constraints(bundled(), instructions);
  EXPECT_GE(m.set_accuracy, 0.95) << to_json(m).dump(1);
  EXPECT_GE(m.refusal_accuracy, 0.95) << to_json(m).dump(1);
  EXPECT_GT(m.refusals, 0);
  EXPECT_GT(m.sets, 0);
}

}  // namespace
}  // namespace slgp::language

namespace slgp::language {
namespace {

// The same on the other bundled maps: four doors a wall (no middle door;
// the palette's colours not at every wall), and three walls (no "twice").
TEST(RouteConstraints, HeldOutConstraintInstructionsOnTheOtherBundledMaps) {
  for (const char* name : {"four-doors", "three-walls"}) {
    const maze::Maze maze = maze::Maze::load(render::find_asset(std::string("maps/") + name + ".map").string());
    Aligner aligner =
        Aligner::load_file(render::find_asset(std::string("models/maps/") + name + "/lang/aligner.ckpt").string(), maze);
    const ConstraintMetrics m = evaluate_constraints(aligner, constraint_instructions(maze, 8, 11));
    EXPECT_GE(m.set_accuracy, 0.95) << name << to_json(m).dump(1);
    EXPECT_GE(m.refusal_accuracy, 0.95) << name << to_json(m).dump(1);
    EXPECT_GT(m.sets, 50) << name;
  }
}

}  // namespace
}  // namespace slgp::language

namespace slgp::language {
namespace {

// No plain held-out instruction of any bundled map, with or without typos,
// reaches the grammar (a typo corrected into "two" or "no" would): each is
// read by the aligner alone, exactly as before constraints existed.
TEST(RouteConstraints, NoHeldOutRouteInstructionIsReadAsAConstraint) {
  for (const char* name : {"colordoor", "four-doors", "three-walls"}) {
    const maze::Maze maze = maze::Maze::load(render::find_asset(std::string("maps/") + name + ".map").string());
    const std::string path = std::string(name) == "colordoor" ? "models/lang/aligner.ckpt"
                                                             : std::string("models/maps/") + name + "/lang/aligner.ckpt";
    Aligner aligner = Aligner::load_file(render::find_asset(path).string(), maze);
    const std::optional<Corpus> corpus = corpus_of(aligner);
    ASSERT_TRUE(corpus) << name;
    int checked = 0;
    for (const double typos : {0.0, 1.0}) {
      for (const Instruction& in : generate_instructions(*corpus, Split::kHeldOut, 3, {.typo_probability = typos},
                                                         aligner.encoder().lexicon(), 31, maze)) {
        const Match m = aligner.match(in.text);
        EXPECT_FALSE(m.constrained) << name << ": " << in.text;
        ++checked;
      }
    }
    EXPECT_GT(checked, 100) << name;
  }
}

}  // namespace
}  // namespace slgp::language

#include <nlohmann/json.hpp>

#include "slgp/engine/language/route_episodes.h"
#include "test_util.h"

namespace slgp::language {
namespace {

// Constraint episodes: each matched from its own start towards its own goal,
// the route followed inside its set; a finished episode outside its set is
// counted as a forbidden crossing.
TEST(ConstraintEpisodes, EachFollowsARouteOfItsSet) {
  const std::vector<RouteEpisode> episodes = constraint_episodes(bundled(), 16, 3);
  ASSERT_EQ(episodes.size(), 16u);
  std::set<std::string> instructions;
  for (const RouteEpisode& e : episodes) {
    EXPECT_FALSE(e.spec.instruction_refused) << e.instruction << ": " << e.refusal;
    ASSERT_FALSE(e.allowed_routes.empty()) << e.instruction;
    EXPECT_NE(std::find(e.allowed_routes.begin(), e.allowed_routes.end(), e.spec.instructed_route),
              e.allowed_routes.end())
        << e.instruction;
    EXPECT_TRUE(e.spec.lateral_targets) << e.instruction;
    instructions.insert(e.instruction);
  }
  EXPECT_GT(instructions.size(), 8u) << "the episodes draw round the templates";
  std::vector<planner::EpisodeResult> results(episodes.size());
  for (size_t i = 0; i < episodes.size(); ++i) results[i].route = episodes[i].spec.instructed_route;
  EXPECT_EQ(forbidden_crossings(episodes, results), 0);
  // A route outside the first episode's set is a crossing; an unfinished one (-1) is not counted.
  for (int r = 0; r < 9; ++r) {
    if (std::find(episodes[0].allowed_routes.begin(), episodes[0].allowed_routes.end(), r) ==
        episodes[0].allowed_routes.end()) {
      results[0].route = r;
      break;
    }
  }
  results[1].route = -1;
  EXPECT_EQ(forbidden_crossings(episodes, results), 1);
}

TEST(ConstraintEpisodes, EvaluateRunsThemAndRefusesBadCounts) {
  const auto r = test::run_slgp("evaluate --methods slgp_lang --constraint-episodes 2 --max-steps 5 --threads 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j.at("constraint_episodes"), 2);
  EXPECT_EQ(j.at("allowed_routes").size(), 2u);
  EXPECT_EQ(j.at("methods").at(0).at("forbidden_crossings"), 0);
  for (const char* bad : {"--constraint-episodes -3", "--constraint-episodes 2 --per-route 1"}) {
    const auto refused = test::run_slgp(std::string("evaluate --methods slgp_lang ") + bad);
    EXPECT_NE(refused.exit_code, 0) << bad;
    EXPECT_NE(refused.output.find("constraint-episodes"), std::string::npos) << bad << ": " << refused.output;
  }
}

// slgp match prints the set, its constraints and the route followed.
TEST(ConstraintEpisodes, MatchCommandPrintsTheSet) {
  const auto r = test::run_slgp("match --json \"go through any door except red\"");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("routes"), nlohmann::json::parse("[0, 1, 3, 4]"));
  EXPECT_EQ(j.at("route_set").size(), 4u);
  EXPECT_TRUE(j.at("constrained").get<bool>());
  EXPECT_FALSE(j.at("constraints").empty());
  EXPECT_TRUE(j.at("chosen_route").is_number());
  const auto contradiction = test::run_slgp("match \"red then red, but avoid red\"");
  EXPECT_EQ(contradiction.exit_code, 3) << contradiction.output;
  EXPECT_NE(contradiction.output.find("contradiction"), std::string::npos) << contradiction.output;
  const auto from = test::run_slgp("match --json --from 3 3 \"the nearest door, then the blue door\"");
  ASSERT_EQ(from.exit_code, 0) << from.output;
  EXPECT_EQ(nlohmann::json::parse(from.output).at("routes"), nlohmann::json::parse("[1]"));
  EXPECT_NE(test::run_slgp("match --from 3 \"the nearest door\"").exit_code, 0);
  EXPECT_NE(test::run_slgp("match --from 0 0 \"the nearest door\"").exit_code, 0);  // inside the border wall
}

}  // namespace
}  // namespace slgp::language

namespace slgp::language {
namespace {

// Phrasings written after the grammar, none of them in its held-out set:
// typos, capitals and punctuation, "anything but", ellipsis ("but not at the
// second"), alternatives, exactly once, determiners ("any red doors").
TEST(RouteConstraints, PhrasingsBeyondTheHeldOutSet) {
  struct Case {
    std::string text;
    std::vector<int> routes;
    std::string rejection;  // expected refusal code, or empty
  };
  const std::vector<Case> cases = {
      {"avoid the red door", {0, 1, 3, 4}, ""},
      {"go anywhere but through red", {0, 1, 3, 4}, ""},
      {"don't go through any red doors", {0, 1, 3, 4}, ""},
      {"never use red", {0, 1, 3, 4}, ""},
      {"no blue doors please", {0, 2, 6, 8}, ""},
      {"take any route that does not include green", {4, 5, 7, 8}, ""},
      {"i want to avoid green and blue", {8}, ""},
      {"the first door must not be red", {0, 1, 2, 3, 4, 5}, ""},
      {"the second door should not be green", {1, 2, 4, 5, 7, 8}, ""},
      {"go through red at the first wall but not at the second", {6, 7}, ""},
      {"go through blue twice", {4}, ""},
      {"take the green door both times", {0}, ""},
      {"use the same colour for both doors", {0, 4, 8}, ""},
      {"the same door twice", {0, 4, 8}, ""},
      {"use two different colours", {1, 2, 3, 5, 6, 7}, ""},
      {"don't use the same colour twice", {1, 2, 3, 5, 6, 7}, ""},
      {"take the left door", {0, 1, 2}, ""},
      {"take the leftmost door then the rightmost door", {1}, ""},
      {"go through the middle door of each wall", {3}, ""},
      {"the right door at the second wall", {1, 4, 7}, ""},
      {"go through the door closest to you", {3, 4, 5}, ""},
      {"red first, then avoid blue", {6, 8}, ""},
      {"red, then any door except green", {7, 8}, ""},
      {"blue then not red", {3, 4}, ""},
      {"go through the red door, then through whichever door you like except blue", {6, 8}, ""},
      {"green or red first, then blue", {1, 7}, ""},
      {"either the blue or the green door first", {0, 1, 2, 3, 4, 5}, ""},
      {"skip red entirely", {0, 1, 3, 4}, ""},
      {"avoid both red doors", {0, 1, 3, 4}, ""},
      {"stay clear of blue", {0, 2, 6, 8}, ""},
      {"go through red twice, but avoid red", {}, "contradiction"},
      {"take green then blue but never blue", {}, "contradiction"},
      {"avoid all the doors", {}, "empty_set"},
      {"avoid red, green and blue", {}, "empty_set"},
      {"go red then green", {6}, ""},
      {"not red", {0, 1, 3, 4}, ""},
      {"anything except the blue door at the second wall", {0, 2, 3, 5, 6, 8}, ""},
      {"red at the first wall, and avoid the left door at the second wall", {6, 7}, ""},
      {"go through the left door and then the red one", {2}, ""},
      {"avoid the rde door", {0, 1, 3, 4}, ""},
      {"dont take the bleu door", {0, 2, 6, 8}, ""},
      {"go throught any door exept green", {4, 5, 7, 8}, ""},
      {"Avoid RED!", {0, 1, 3, 4}, ""},
      {"please, no green.", {4, 5, 7, 8}, ""},
      {"first the green door, then anything but green", {1, 2}, ""},
      {"any door at the first wall, then the red door", {2, 5, 8}, ""},
      {"take the red door twice", {8}, ""},
      {"red both times", {8}, ""},
      {"always take blue", {4}, ""},
      {"the same colour at every wall, but not green", {4, 8}, ""},
      {"different doors each time, and never red", {1, 3}, ""},
      {"through the leftmost opening at the second wall", {2, 5, 8}, ""},
      {"the rightmost door first and then the leftmost", {8}, ""},
      {"not the left door", {3, 4, 6, 7}, ""},
      {"avoid the left doors", {3, 4, 6, 7}, ""},
      {"green or blue at the second wall", {0, 1, 3, 4, 6, 7}, ""},
      {"take the blue door after the red one, avoiding green", {7}, ""},
      {"avoid red at the second wall", {0, 1, 3, 4, 6, 7}, ""},
      {"at the first wall avoid blue, at the second avoid green", {1, 2, 7, 8}, ""},
      {"go through green but don't go through green twice", {1, 2}, ""},
      {"green then green again", {0}, ""},
      {"red or blue, then green or blue", {3, 4, 6, 7}, ""},
      {"neither red nor blue", {0}, ""},
      {"nothing red", {0, 1, 3, 4}, ""},
      {"go through the red door then the green door", {6}, ""},
      {"first blue then red", {5}, ""},
  };
  int right = 0;
  for (const Case& c : cases) {
    const Match m = bundled().match(c.text);
    const bool ok = c.rejection.empty() ? m.accepted && m.routes == c.routes
                                        : !m.accepted && rejection_code(m.rejection) == c.rejection;
    EXPECT_TRUE(ok) << c.text << ": " << (m.accepted ? "accepted" : m.reason);
    right += ok;
  }
  EXPECT_EQ(right, static_cast<int>(cases.size()));
}

}  // namespace
}  // namespace slgp::language
