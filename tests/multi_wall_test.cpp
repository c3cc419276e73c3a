// Language and planning on maps other than ColorDoor (issue 18): the lexicon
// takes the map's palette, the corpus gives as many clauses as walls and
// one-door instructions for any wall, the aligner learns one lateral target
// per wall and which wall a one-door instruction names, and the planner's
// stage-aware targets, route field and crossing cost follow every wall, so a
// three-wall route is walked end to end.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "planner_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/corpus.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/route_field.h"
#include "slgp/render/assets.h"
#include "language_test_util.h"
#include "test_util.h"

namespace slgp {
namespace {

using language::Rejection;

const maze::Maze& three_walls() {
  static const maze::Maze m = maze::Maze::load(render::find_asset("maps/three-walls.map").string());
  return m;
}

const maze::Maze& four_doors() {
  static const maze::Maze m = maze::Maze::load(render::find_asset("maps/four-doors.map").string());
  return m;
}

const language::Lexicon& base_lexicon() {
  static const language::Lexicon l =
      language::Lexicon::load_file(render::find_asset("language/lexicon.json").string());
  return l;
}

const language::Corpus& corpus() {
  static const language::Corpus c =
      language::load_corpus(render::find_asset("language/templates.txt").parent_path().string());
  return c;
}

// An aligner trained on three-walls for a few epochs, once for the tests below.
language::Aligner& three_wall_aligner() {
  static language::Aligner aligner = [] {
    const test::TempDir dir;
    const language::AlignerTrainConfig train = test::small_aligner_training(60, 4, 4);
    const std::string path = dir.file("aligner.ckpt");
    language::train_aligner(corpus(), base_lexicon(), {}, {}, train, path, {}, {}, nullptr, three_walls());
    return language::Aligner::load_file(path, three_walls());
  }();
  return aligner;
}

// ---------------------------------------------------------------- lexicon and corpus

TEST(MultiWallLexicon, ColoursComeFromThePalette) {
  const language::Lexicon four = base_lexicon().for_maze(four_doors());
  EXPECT_EQ(four.colors(), four_doors().palette());
  EXPECT_EQ(four.classify("yellow"), language::WordClass::kColor);
  EXPECT_EQ(four.color_index("yellow"), 3);
  EXPECT_EQ(base_lexicon().classify("yellow"), language::WordClass::kUnknownColor) << "not a ColorDoor colour";
  const auto unknown = four.unknown_colors();
  EXPECT_EQ(std::count(unknown.begin(), unknown.end(), "yellow"), 0);
  EXPECT_GT(std::count(unknown.begin(), unknown.end(), "purple"), 0);
  EXPECT_EQ(language::analyze_instruction("the yellow door then the red door", four).rejection, Rejection::kNone);
  EXPECT_EQ(language::analyze_instruction("the yellow door then the red door", base_lexicon()).rejection,
            Rejection::kUnknownColor);
  EXPECT_EQ(four.walls(), 2);
}

TEST(MultiWallLexicon, ARouteNamesOneDoorPerWall) {
  const language::Lexicon three = base_lexicon().for_maze(three_walls());
  EXPECT_EQ(three.walls(), 3);
  const auto rejection = [&](const char* text) { return language::analyze_instruction(text, three).rejection; };
  EXPECT_EQ(rejection("green then blue then red"), Rejection::kNone);
  EXPECT_EQ(rejection("the red door at the third wall"), Rejection::kNone);
  EXPECT_EQ(rejection("green then blue"), Rejection::kTooFewDoors);
  EXPECT_EQ(rejection("green then blue then red then green"), Rejection::kTooManyDoors);
  EXPECT_EQ(rejection("the green door, then the door, then the red door"), Rejection::kColorlessDoor);
  // On ColorDoor two colours are a whole route and three too many.
  EXPECT_EQ(language::analyze_instruction("green then blue", base_lexicon()).rejection, Rejection::kNone);
  EXPECT_EQ(language::analyze_instruction("green then blue then red", base_lexicon()).rejection,
            Rejection::kTooManyDoors);
}

TEST(MultiWallCorpus, TemplatesNameOneWallOrEveryWallFromA) {
  const nlohmann::json vocabulary = corpus().vocabulary_json;
  EXPECT_NO_THROW(language::parse_corpus("train | x | {A} then {B} then {C}\n", vocabulary));
  EXPECT_NO_THROW(language::parse_corpus("train | x | {C} {door}\n", vocabulary));
  try {
    language::parse_corpus("train | x | {A} then {C}\n", vocabulary);
    FAIL() << "a template skipping wall B was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("line 1"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("{A} to {C}"), std::string::npos) << e.what();
  }
  EXPECT_THROW(language::parse_corpus("train | x | go to the goal\n", vocabulary), Error);
}

TEST(MultiWallCorpus, InstructionsCoverEveryRouteAndEveryWallsDoors) {
  const maze::Maze& m = three_walls();
  const language::Lexicon lexicon = base_lexicon().for_maze(m);
  const auto instructions =
      language::generate_instructions(corpus(), language::Split::kTrain, 1, {.typo_probability = 0}, lexicon, 3, m);
  std::vector<int> per_route(static_cast<size_t>(m.route_count()), 0);
  std::vector<int> per_wall(3, 0);
  for (const language::Instruction& in : instructions) {
    const language::Analysis a = language::analyze_instruction(in.text, lexicon);
    ASSERT_EQ(a.rejection, Rejection::kNone) << in.text << ": " << a.reason;
    if (in.one_door) {
      ASSERT_GE(in.wall, 0);
      ++per_wall[static_cast<size_t>(in.wall)];
      EXPECT_EQ(a.colors.size(), 1u) << in.text;
      EXPECT_EQ(in.route, -1);
    } else {
      ASSERT_GE(in.route, 0);
      ++per_route[static_cast<size_t>(in.route)];
      EXPECT_EQ(a.colors.size(), 3u) << in.text;
      EXPECT_EQ(in.colors, m.route_colors(in.route));
    }
  }
  for (int r = 0; r < m.route_count(); ++r) EXPECT_GT(per_route[static_cast<size_t>(r)], 0) << "route " << r;
  for (int w = 0; w < 3; ++w) EXPECT_GT(per_wall[static_cast<size_t>(w)], 0) << "one-door at wall " << w;
  // Negatives on three walls include too few doors, each rejected for its reason.
  const auto negatives = language::negative_instructions(corpus(), lexicon, 4, 9, m);
  EXPECT_TRUE(std::any_of(negatives.begin(), negatives.end(),
                          [](const auto& n) { return n.expected == Rejection::kTooFewDoors; }));
  for (const auto& n : negatives) {
    const language::Analysis a = language::analyze_instruction(n.text, lexicon);
    // The matcher's refusals, not the lexical analysis's: the aligner's, and the constraint grammar's.
    if (n.expected == Rejection::kNoMatch || n.expected == Rejection::kInconsistent ||
        n.expected == Rejection::kContradiction || n.expected == Rejection::kEmptySet) {
      continue;
    }
    EXPECT_EQ(a.rejection, n.expected) << n.text << ": " << a.reason;
  }
}

// ---------------------------------------------------------------- aligner

TEST(MultiWallAligner, OneLateralTargetPerWall) {
  language::Aligner& a = three_wall_aligner();
  ASSERT_EQ(a.walls(), 3);
  EXPECT_TRUE(a.has_wall_head());
  EXPECT_EQ(a.centroids().cols(), 27);
  // The signature is scaled by the map's doors: their mean centre and spacing.
  EXPECT_FLOAT_EQ(a.config().signature_center, 9.5f);
  EXPECT_FLOAT_EQ(a.config().signature_scale, 6.0f);
  const language::Match m = a.match("take the blue door, then the red door, then the green door");
  ASSERT_TRUE(m.accepted) << m.reason;
  const int route = m.routes.front();
  EXPECT_EQ(three_walls().route_colors(route), (std::vector<int>{1, 2, 0}));
  ASSERT_TRUE(m.lateral_targets);
  ASSERT_EQ(m.lateral_targets->size(), 3u);
  const std::vector<int> slots = three_walls().route_slots(route);
  for (int w = 0; w < 3; ++w) {
    EXPECT_NEAR((*m.lateral_targets)[static_cast<size_t>(w)], three_walls().door(w, slots[static_cast<size_t>(w)]).x_center(),
                0.5f)
        << "wall " << w;
  }
  EXPECT_EQ(to_json(m, three_walls())["lateral_targets"].size(), 3u);
}

TEST(MultiWallAligner, AOneDoorInstructionNamesItsWall) {
  language::Aligner& a = three_wall_aligner();
  const language::Match m = a.match("take the red door at the third wall");
  ASSERT_TRUE(m.accepted) << m.reason;
  EXPECT_TRUE(m.one_door);
  EXPECT_EQ(m.wall, 2);
  EXPECT_EQ(m.routes.size(), 9u) << "every route through wall C's red door";
  ASSERT_TRUE(m.lateral_targets);
  EXPECT_TRUE(std::isnan((*m.lateral_targets)[0]));
  EXPECT_TRUE(std::isnan((*m.lateral_targets)[1]));
  EXPECT_NEAR((*m.lateral_targets)[2], three_walls().door(2, three_walls().slot_with_color(2, 2)).x_center(), 0.5f);
  // A wrong route is never accepted for a whole-route instruction.
  const auto heldout = language::generate_instructions(corpus(), language::Split::kHeldOut, 1, {},
                                                       a.encoder().lexicon(), 17, three_walls());
  const language::MatchMetrics metrics = language::evaluate_matches(a, heldout, "heldout");
  EXPECT_GT(metrics.accuracy, 0.5) << to_json(metrics).dump(1);
}

TEST(MultiWallAligner, RefusesToLoadOnAnotherMap) {
  const test::TempDir dir;
  three_wall_aligner().save_file(dir.file("a.ckpt"), {});
  EXPECT_NO_THROW(language::Aligner::load_file(dir.file("a.ckpt"), three_walls()));
  try {
    language::Aligner::load_file(dir.file("a.ckpt"));
    FAIL() << "a three-walls aligner loaded on ColorDoor";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("three-walls"), std::string::npos) << e.what();
  }
}

TEST(MultiWallAligner, NoWallNamedMeansWallAAndAnUnsureHeadIsRefused) {
  language::Aligner& a = three_wall_aligner();
  // No word names a wall: the first door, whatever the head would say.
  for (const char* text : {"at first cross the red gap", "take the red door", "to start go through the red door"}) {
    const language::Match m = a.match(text);
    EXPECT_TRUE(m.one_door) << text;
    EXPECT_FALSE(m.names_wall) << text;
    EXPECT_EQ(m.wall, 0) << text;
  }
  const language::Match named = a.match("take the red door at the third wall");
  EXPECT_TRUE(named.names_wall);
  EXPECT_EQ(named.wall, 2);
  // The same aligner asking for more confidence than any head can give refuses
  // a wall-naming one-door instruction, with the wall shares and a way out.
  const test::TempDir dir;
  a.save_file(dir.file("a.ckpt"), {});
  nn::Checkpoint checkpoint = nn::load_checkpoint(dir.file("a.ckpt"), language::kAlignerKind, "test");
  checkpoint.metadata["aligner"]["min_wall_probability"] = 1.5;
  nn::save_checkpoint(dir.file("strict.ckpt"), checkpoint);
  language::Aligner strict = language::Aligner::load_file(dir.file("strict.ckpt"), three_walls());
  const language::Match refused = strict.match("take the red door at the third wall");
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.rejection, Rejection::kAmbiguousWall);
  EXPECT_NE(refused.reason.find("name the wall"), std::string::npos) << refused.reason;
  EXPECT_NE(refused.reason.find("shares: A "), std::string::npos) << refused.reason;
  EXPECT_TRUE(strict.match("take the red door").accepted) << "no wall named: wall A, no head consulted";
  EXPECT_TRUE(strict.match("take the blue door, then the red door, then the green door").accepted);
}

TEST(MultiWallEncoder, AColourIsBoundToTheWallMarkerOfItsPhrase) {
  const language::Lexicon lexicon = base_lexicon().for_maze(three_walls());
  auto features = [&](int version, const char* text) {
    language::EncoderConfig config;
    config.features_version = version;
    const language::HashedEncoder encoder(config, lexicon);
    const std::vector<std::string> f = encoder.feature_strings(encoder.analyze(text));
    return std::set<std::string>(f.begin(), f.end());
  };
  const char* text = "the red door at the third wall, the blue door at the first wall and the green door in wall b";
  const std::set<std::string> v3 = features(3, text);
  EXPECT_TRUE(v3.contains("cw:red<third_wall"));
  EXPECT_TRUE(v3.contains("cw:blue<first_wall"));
  EXPECT_TRUE(v3.contains("cw:green<wall_b"));
  // The clause before is not blue's: no neighbour binding for a colour bound in its phrase.
  EXPECT_FALSE(v3.contains("cl:third_wall>blue"));
  EXPECT_FALSE(v3.contains("cl:and>green"));
  // Version 2 (aligners trained before) keeps its strings.
  const std::set<std::string> v2 = features(2, text);
  EXPECT_TRUE(v2.contains("cd:red<third_wall"));
  EXPECT_TRUE(v2.contains("cl:third_wall>blue"));
  EXPECT_FALSE(v2.contains("cw:red<third_wall"));
  // A connector across a door noun stays a cd: binding, and the colour keeps its neighbours.
  const std::set<std::string> connector = features(3, "the red door and the blue door, then the green door");
  EXPECT_TRUE(connector.contains("cd:red<and"));
  EXPECT_TRUE(connector.contains("cl:and>blue"));
  // Prefix ordinals bind the same way: "the third door is red".
  EXPECT_TRUE(features(3, "the third door is red").contains("cw:third>red"));
}

TEST(MultiWallLexicon, AWallMarkerMustBeAMarker) {
  nlohmann::json json = base_lexicon().to_json();
  EXPECT_TRUE(base_lexicon().is_wall_marker("third"));
  EXPECT_FALSE(base_lexicon().is_wall_marker("then"));
  json["wall_markers"].push_back("gate");
  try {
    language::Lexicon::from_json(json);
    FAIL() << "a wall marker that is not a marker was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'gate'"), std::string::npos) << e.what();
  }
  json.erase("wall_markers");
  EXPECT_FALSE(language::Lexicon::from_json(json).has_wall_markers()) << "lexicons from before wall markers";
}

// ---------------------------------------------------------------- planning

planner::PlanningModels models_on(const maze::Maze& m) {
  planner::PlanningModels models = planner::test::tiny_models();
  models.maze = m;
  return models;
}

TEST(MultiWallPlanning, ChooseRouteTriesEveryRoute) {
  const maze::Maze& m = three_walls();
  // Straight up the right-hand column: blue at A (x 15.5), green at B (15.5), red at C (15.5).
  const planner::DoorChoice d = planner::choose_route(m, 15.5f, 3.0f, 15.5f, 18.0f);
  EXPECT_EQ(d, (planner::DoorChoice{2, 2, 2}));
  const planner::RouteField field(m, 15.5f, 18.0f, d);
  EXPECT_LT(field(15.5f, 18.0f), 0.3f);
  EXPECT_GT(field(12.5f, 5.5f), 100.0f) << "inside wall A between two doors";
  EXPECT_EQ(planner::doors_from_targets(m, {3.4f, std::nanf(""), 15.2f}),
            (planner::DoorChoice{0, planner::kAnyDoor, 2}));
}

class LateralProbe : public planner::CemPlanner {
 public:
  explicit LateralProbe(const maze::Maze& m) : CemPlanner("probe", {}, models_on(m)) {}
  using CemPlanner::lateral_target;
};

TEST(MultiWallPlanning, StageAwareTargetsFollowEveryWall) {
  LateralProbe p(three_walls());
  Rng rng(1);
  const planner::LateralTargets targets = {3.5f, std::nanf(""), 15.5f};
  for (const auto& [y, expected] : {std::pair{3.0f, 3.5f}, std::pair{8.0f, 12.0f}, std::pair{13.0f, 15.5f},
                                    std::pair{18.0f, 12.0f}}) {
    p.begin({{9.5f, y, 0, 0}, 12.0f, 18.0f, targets}, rng);
    EXPECT_FLOAT_EQ(p.lateral_target(y), expected) << "y " << y;
  }
  // One target per wall: two for a three-wall map is refused.
  EXPECT_THROW(p.begin({{9.5f, 3.0f, 0, 0}, 12.0f, 18.0f, planner::LateralTargets{3.5f, 9.5f}}, rng), Error);
}

TEST(MultiWallPlanning, AThreeWallRouteIsWalkedEndToEnd) {
  // The privileged reference planner (simulator and true labels) on three-walls,
  // told the doors of the all-blue route by their lateral targets.
  const maze::Maze& m = three_walls();
  auto reference = planner::make_planner("reference", models_on(m));
  const int route = m.route_id(std::vector<int>{2, 0, 1});  // blue at every wall: x 15.5, 3.5, 9.5
  planner::EpisodeSpec spec;
  spec.start = {9.5f, 3.0f, 0.0f, 0.0f};
  spec.goal_x = 9.5f;
  spec.goal_y = 18.0f;
  spec.instructed_route = route;
  planner::LateralTargets targets;
  for (int w = 0; w < 3; ++w) targets.push_back(m.door(w, m.route_slots(route)[static_cast<size_t>(w)]).x_center());
  spec.lateral_targets = targets;
  Rng rng(3);
  const planner::EpisodeResult r = planner::run_episode(*reference, spec, rng);
  EXPECT_TRUE(r.success) << "goal distance " << r.goal_distance << " after " << r.steps << " steps";
  EXPECT_EQ(r.route, route) << "the route taken is the instructed one";
  EXPECT_EQ(r.collisions, 0);
  const language::RouteConfusion c = language::route_confusion({r}, m.route_count());
  EXPECT_EQ(c[static_cast<size_t>(route)][static_cast<size_t>(route)], 1);
  EXPECT_NE(language::format_confusion(c, m).find("26 "), std::string::npos) << "27 routes labelled";
}

// ---------------------------------------------------------------- commands

TEST(MultiWallCommands, TheStepLimitIsTheMapsUnlessGiven) {
  // random never reaches the goal: its episodes run to the limit.
  const auto r = test::run_slgp("evaluate --methods random --episodes 1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["methods"][0]["steps"]["mean"].get<double>(), maze::bundled_colordoor().physics().max_steps);
  const auto limited = test::run_slgp("evaluate --methods random --episodes 1 --max-steps 7 --json");
  ASSERT_EQ(limited.exit_code, 0) << limited.output;
  EXPECT_EQ(nlohmann::json::parse(limited.output.substr(limited.output.find('{')))["methods"][0]["steps"]["mean"], 7.0);
}

TEST(MultiWallCommands, ModelsAndAlignersAreRefusedOnAnotherMap) {
  const std::string three = render::find_asset("maps/three-walls.map").string();
  const std::string models = render::find_asset("models/wm/world_model.ckpt").parent_path().parent_path().string();
  const test::TempDir dir;
  // A map with no bundled models of its own: planned with the general models, or, with --models
  // map, a message naming `slgp prepare`; the simulator planners need none.
  test::expect_commands({{"maps generate --seed 3 --count 1 --walls 2 --out '" + dir.file("maps") + "'", 0, "1 valid maps"}});
  const std::string generated = dir.file("maps/gen-3-0.map");
  test::expect_commands({
      {"plan --map '" + generated + "' --set iterations=1", 0, "bundled general models"},
      {"plan --map '" + generated + "' --set iterations=1 --models map", 1, "has no bundled models"},
      {"evaluate --map '" + generated + "' --episodes 1 --models map", 1, "slgp prepare --map"},
      {"explore --measure --repetitions 1 --map '" + generated + "' --models map", 1, "has no bundled models"},
      {"evaluate --map '" + generated + "' --episodes 1 --methods reference --max-steps 5", 0, "reference"},
      {"evaluate --map '" + generated + "' --episodes 1 --methods reference,slgp --models map", 1,
       "has no bundled models"},
      // ColorDoor's models and aligner, given explicitly, are refused on another map.
      {"plan --map '" + three + "' --set iterations=1 --wm '" + models + "/wm' --clf '" + models + "/clf' --uncalibrated", 1,
       "trained on the map 'colordoor'"},
      {"match --map '" + three + "' --lang '" + models + "/lang' 'green then blue then red'", 1,
       "trained on the map 'colordoor'"},
      {"match --map /nonexistent.map 'green then blue'", 1, "cannot read the map"},
      {"evaluate --max-steps 0 --episodes 1", 1, "--max-steps: Value 0 not in range 1 to 1000000"},
      {"train-lang --map /nonexistent.map --out '" + dir.file("lang") + "'", 1, "cannot read the map"},
      {"reproduce --quick --map /nonexistent.map --out '" + dir.file("r") + "'", 1, "cannot read the map"},
  });
  EXPECT_FALSE(std::filesystem::exists(dir.file("lang/aligner.ckpt")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("r")));
  // Its instructions: an aligner trained on the map's first use, kept in the cache, read from there next time.
  ::setenv("SLGP_CACHE", dir.file("cache").c_str(), 1);
  const maze::Maze map = maze::Maze::load(generated);
  const auto colour = [&](int wall) { return map.palette()[static_cast<size_t>(map.walls()[static_cast<size_t>(wall)].doors[0].color)]; };
  const std::string colours = colour(0) + " then " + colour(1);
  const auto first = test::run_slgp("match --map '" + generated + "' '" + colours + "'");
  EXPECT_TRUE(first.exit_code == 0 || first.exit_code == 3) << first.output;
  EXPECT_NE(first.output.find("training one on its first use"), std::string::npos) << first.output;
  const std::string cached = dir.file(fmt::format("cache/aligners/gen-3-0-{:016x}/aligner.ckpt", map.hash()));
  EXPECT_TRUE(std::filesystem::exists(cached));
  const auto second = test::run_slgp("match --map '" + generated + "' '" + colours + "'");
  EXPECT_EQ(second.exit_code, first.exit_code) << second.output;
  EXPECT_EQ(second.output.find("first use"), std::string::npos) << second.output;
  ::unsetenv("SLGP_CACHE");
  // A run folder keeps its map: resuming it on another is refused, naming both.
  test::expect_commands({{"reproduce --quick --only collect --out '" + dir.file("run") + "'", 0, "collect"}});
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/seed-42/map.map")));
  test::expect_commands({{"reproduce --quick --only collect --map '" + three + "' --out '" + dir.file("run") + "'", 1,
                          "made on the map 'colordoor'"}});
}

}  // namespace
}  // namespace slgp
