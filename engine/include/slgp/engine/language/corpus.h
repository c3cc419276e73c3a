// The instruction corpus generator (SPEC §6): paraphrase templates with
// slots ({A}, {B} the route's door colours; {door}, {go_through}, {then}, …
// from a vocabulary of synonyms), realised with random fillers and surface
// noise — capitalisation, punctuation, extra spaces and typos that the
// spelling corrector can undo. Templates are split into train and held-out
// sets by the template file itself, so held-out instructions come from
// sentence structures the aligner never saw. Negative instructions (unknown
// colours, three doors, no door, gibberish, negations) test rejection.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/language/instruction_text.h"
#include "slgp/engine/language/lexicon.h"
#include "slgp/engine/rng.h"

namespace slgp::language {

enum class Split { kTrain, kHeldOut };
std::string_view split_name(Split split);

struct Template {
  int id = 0;  // 0-based line order among templates
  Split split = Split::kTrain;
  std::string family;  // forward, ordinal, after, before, single, ...
  std::string text;
  bool one_door = false;  // no {B}: the instruction constrains wall A only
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
// an unknown slot, or a template without {A}.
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
  int route = -1;    // two-door instructions: route id 0..8; one-door: -1
  int color_a = -1;  // colour index of the door at wall A (always set)
  int typos = 0;
};

// One instruction from template `t` for the doors (color_a, color_b);
// color_b is ignored for one-door templates.
Instruction realize(const Template& t, int color_a, int color_b, const Corpus& corpus, const NoiseConfig& noise,
                    const Lexicon& lexicon, Rng& rng);

// Every template of `split`, every target (9 routes, or 3 wall-A colours for
// one-door templates), `draws` realisations each; item k draws from
// Rng::stream(seed, k).
std::vector<Instruction> generate_instructions(const Corpus& corpus, Split split, int draws, const NoiseConfig& noise,
                                               const Lexicon& lexicon, uint64_t seed);

// A typo in `word` (transposition, deletion, duplication or a neighbouring
// key) that is not a known word and that correct_spelling() maps back to
// `word`; nullopt when none was found in a few tries.
std::optional<std::string> make_typo(const std::string& word, const Lexicon& lexicon, Rng& rng);

struct NegativeInstruction {
  std::string text;
  Rejection expected;  // the rejection the matcher must give
};
// Instructions that must be rejected: unknown colours, three doors, doors
// without colours, negations, gibberish, bad bytes.
std::vector<NegativeInstruction> negative_instructions(const Corpus& corpus, const Lexicon& lexicon, int per_kind,
                                                       uint64_t seed);

}  // namespace slgp::language
