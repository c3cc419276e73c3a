// The instruction corpus generator (SPEC §6): paraphrase templates with
// slots ({A}, {B}, {C}, … the colours of the route's doors at walls A, B, C;
// {door}, {go_through}, {then}, … from a vocabulary of synonyms), realised
// for a maze — a template naming every wall is a whole route, one naming a
// single wall of several a one-door instruction — with random fillers and surface
// noise — capitalisation, punctuation, extra spaces and typos that the
// spelling corrector can undo. Templates are split into train and held-out
// sets by the template file itself, so held-out instructions come from
// sentence structures the aligner never saw. Negative instructions (unknown
// colours, three doors, no door, gibberish, contradicting constraints) test rejection.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/language/instruction_text.h"
#include "slgp/engine/language/lexicon.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/rng.h"

namespace slgp::language {

enum class Split { kTrain, kHeldOut };
std::string_view split_name(Split split);

struct Template {
  int id = 0;  // 0-based line order among templates
  Split split = Split::kTrain;
  std::string family;  // forward, ordinal, after, before, single, ...
  std::string text;
  std::vector<int> walls;  // the walls it names a colour for ({A}: 0, {B}: 1, ...), ascending

  // On a maze of `wall_count` walls: names every wall (a whole route) ...
  bool whole_route(int wall_count) const;
  // ... or one wall of several (a one-door instruction); other templates are not used there.
  bool one_door(int wall_count) const;
};

struct Corpus {
  std::vector<Template> templates;
  std::map<std::string, std::vector<std::string>> slots;  // slot name -> fillers ("" allowed)
  std::string templates_text;                             // the source, kept so a checkpoint can carry its corpus
  nlohmann::json vocabulary_json;

  int count(Split split) const;
};

// Parses templates.txt (lines "SPLIT | FAMILY | TEMPLATE", '#' comments) and
// the vocabulary. Throws slgp::Error naming the line of a malformed template,
// an unknown slot, a template without a wall slot, or one whose several wall
// slots skip a wall ({A} and {C} without {B}).
Corpus parse_corpus(const std::string& templates_text, const nlohmann::json& vocabulary);
// FOLDER/templates.txt and FOLDER/vocabulary.json.
Corpus load_corpus(const std::string& folder);

struct NoiseConfig {
  double typo_probability = 0.3;  // chance that an instruction gets typos
  int max_typos = 2;              // typos in such an instruction: 1..max_typos
  bool vary_case = true;          // lower, Sentence, UPPER, Title or rAnDoM case
  bool punctuation = true;        // trailing '.', '!' or nothing; stray commas
  bool extra_spaces = true;       // doubled spaces, leading and trailing blanks
};

struct Instruction {
  std::string text;
  int template_id = -1;
  std::string family;
  Split split = Split::kTrain;
  bool one_door = false;
  int wall = -1;            // one-door: the wall it names
  int route = -1;           // a whole route: its id; one-door: -1
  std::vector<int> colors;  // palette index of the door named at each wall; -1 at a wall it leaves free
  int typos = 0;
};

// One instruction from template `t` for the doors `colors` (a palette index
// per wall of `maze`; walls the template does not name are ignored).
Instruction realize(const Template& t, const std::vector<int>& colors, const maze::Maze& maze, const Corpus& corpus,
                    const NoiseConfig& noise, const Lexicon& lexicon, Rng& rng);

// Every template of `split` usable on the maze, every target (each route for
// a whole-route template, each door of its wall for a one-door one), `draws`
// realisations each (`one_door_draws` for a template naming one wall: a
// one-door instruction, or a route of a one-wall map; -1: `draws`); item k
// draws from Rng::stream(seed, k).
std::vector<Instruction> generate_instructions(const Corpus& corpus, Split split, int draws, const NoiseConfig& noise,
                                               const Lexicon& lexicon, uint64_t seed, const maze::Maze& maze,
                                               int one_door_draws = -1);

// A typo in `word` (transposition, deletion, duplication or a neighbouring
// key) that is not a known word and that correct_spelling() maps back to
// `word`; nullopt when none was found in a few tries.
std::optional<std::string> make_typo(const std::string& word, const Lexicon& lexicon, Rng& rng);

struct NegativeInstruction {
  std::string text;
  Rejection expected;  // the rejection the matcher must give
};
// Instructions that must be rejected on the maze: unknown colours, a door
// more than walls, doors without colours, too few doors (three walls or more),
// constraints that contradict the doors named or leave no route, gibberish, bad bytes.
std::vector<NegativeInstruction> negative_instructions(const Corpus& corpus, const Lexicon& lexicon, int per_kind,
                                                       uint64_t seed, const maze::Maze& maze);

}  // namespace slgp::language
