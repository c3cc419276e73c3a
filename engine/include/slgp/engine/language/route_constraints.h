// Instructions as sets of routes (docs/LANGUAGE.md, "Constraints"): a small
// grammar over an instruction's words for what the hashed encoder cannot
// follow — doors to avoid ("avoid the red door", "anything but green", "not
// blue first"), repetition ("red twice", "the same colour both times"),
// doors by place ("the left door", "the middle door of the second wall",
// "the door nearest to me") — and the set of routes they allow on a map.
// Plain colour clauses ("blue then green") are left to the aligner, which
// reads their order; the grammar reads the rest. Pure functions of the
// words, the lexicon and the map; no learning here.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/language/instruction_text.h"
#include "slgp/engine/language/lexicon.h"
#include "slgp/engine/maze.h"

namespace slgp::language {

// The lexicon with the grammar's words (negations such as "except", "other
// than", "anything but"; "twice", "same", "left", "nearest", ...) added: what
// instructions are analysed with before the grammar reads them.
Lexicon constraint_lexicon(const Lexicon& lexicon);

// One door the instruction refers to.
struct DoorReference {
  enum class Kind {
    kColor,      // "the red door"
    kLeft,       // "the left door", "the leftmost one"
    kRight,      // "the right door"
    kMiddle,     // "the middle door" (a wall with an odd number of doors)
    kNearest,    // "the door nearest to me": of its wall, the one nearest the agent
    kFarthest,   // "the farthest door"
    kAny,        // "any door": no constraint of its own
    kSame,       // "the same colour (door) twice": every wall's door one colour
    kDifferent,  // "two different colours": no colour twice
  };
  Kind kind = Kind::kColor;
  int color = -1;                // kColor: palette index (the first of `alternatives`)
  std::vector<int> alternatives;  // kColor: "red or blue" at one wall
  bool by_aligner = false;       // a plain colour the aligner reads (ConstraintReading::aligner_text)
  int wall = -1;           // named by an ordinal or a wall's name; -1: by its place among the doors named
  bool forbidden = false;  // inside a negation's scope
  int times = 1;           // 2: "twice"; kEveryWall: "both times", "always", "at every wall"
  bool exactly_once = false;  // "red only once": the colour at exactly one wall, whichever
  int token = 0;           // index of the token it was read at
  int excepted = -1;       // forbidden: the token of the "any" door it is excepted from ("any door but red")
  bool implicit = false;   // kAny: not typed, the next door of a clause like "then not green"
  static constexpr int kEveryWall = -1;
};

// What the grammar read.
struct ConstraintReading {
  // False when the instruction has none of the grammar's words: the aligner
  // alone reads it, as before constraints existed.
  bool constrained = false;
  std::vector<DoorReference> doors;  // in the order the route crosses them (after "after" / "before that")
  // The plain colour clauses, for the aligner (empty when the grammar reads
  // every door itself: positions, repetition, or no colour left to read).
  std::string aligner_text;
  Rejection rejection = Rejection::kNone;
  std::string reason;
};
ConstraintReading read_constraints(const Analysis& analysis, const Lexicon& lexicon, const maze::Maze& maze);

// Where "nearest" and "farthest" are measured from: the agent's position
// (the map's start centre when unknown) and the first wall still ahead.
struct ReadingContext {
  std::optional<float> x, y;
  int next_wall = 0;
  // The goal, for the route a set of routes follows (the shortest to it
  // through the route field); the map's goal centre when unknown.
  std::optional<float> goal_x, goal_y;
};
// The context of an agent at (x, y): its position and the first wall above it.
ReadingContext reading_context_at(const maze::Maze& maze, float x, float y);

// The routes a reading allows, intersected with the aligner's routes when it
// read the colour clauses (`aligner_routes`; nullopt: every route), sorted by
// id; or a refusal: the doors named contradict what is forbidden
// (kContradiction), or no route of the map satisfies them all (kEmptySet),
// with a reason naming what clashed.
struct RouteSetResult {
  std::vector<int> routes;
  std::vector<std::string> constraints;  // each constraint in words ("no red door at any wall", ...)
  Rejection rejection = Rejection::kNone;
  std::string reason;
};
RouteSetResult allowed_routes(const ConstraintReading& reading, const maze::Maze& maze,
                              const std::optional<std::vector<int>>& aligner_routes, const ReadingContext& context);

// Held-out constraint instructions (constraint_corpus.cpp): phrasings used
// nowhere else, each with the set it means on the map, computed from its
// template's meaning rather than by the grammar, or the refusal it must get
// (kContradiction, kEmptySet) when that set is empty. `per_template` draws of
// each template that fits the map.
struct ConstraintInstruction {
  std::string text;
  std::string family;        // forbid, forbid_at, mixed, repeat, same, different, place, contradiction, empty
  std::vector<int> routes;   // the set; empty when a refusal is expected
  Rejection expected = Rejection::kNone;
};
std::vector<ConstraintInstruction> constraint_instructions(const maze::Maze& maze, int per_template, uint64_t seed);

// How the matcher does on them: exact sets and the refusals it must give.
struct ConstraintMetrics {
  int instructions = 0, sets = 0, exact_sets = 0, refusals = 0, correct_refusals = 0;
  double set_accuracy = 0, refusal_accuracy = 0;
  std::map<std::string, std::pair<int, int>> by_family;  // family -> {instructions, right}
  std::vector<std::pair<std::string, std::string>> failures;  // (text, what happened), the first few
};
class Aligner;
ConstraintMetrics evaluate_constraints(Aligner& aligner, const std::vector<ConstraintInstruction>& instructions);
nlohmann::ordered_json to_json(const ConstraintMetrics& metrics);

}  // namespace slgp::language
