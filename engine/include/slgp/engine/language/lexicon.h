// The lexicon of the bundled language encoder (SPEC §6): which words are the
// maze's colours, other colours, door nouns, structural markers (connectors,
// ordinals, wall names), negations, and which words are known at all. It is
// data (assets/language/lexicon.json, copied into every aligner checkpoint),
// not semantics: the lexicon says which words the encoder's skeleton keeps;
// what "after" or "second" do to a route is learned by the aligner.
#pragma once

#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/maze.h"

namespace slgp::language {

// Classes in order of precedence: a word listed in two classes takes the first.
enum class WordClass { kUnknown, kColor, kUnknownColor, kNegation, kDoor, kMarker, kWord };

class Lexicon {
 public:
  Lexicon() = default;
  // Throws slgp::Error naming a missing or mistyped field, an empty or
  // repeated colour list, or a wall count below 1. "walls" (the doors a route
  // names) is 2 in lexicons from before maps.
  static Lexicon from_json(const nlohmann::json& json);
  static Lexicon load_file(const std::string& path);
  nlohmann::json to_json() const;

  // This lexicon for a maze: its colours are the maze's palette, in palette
  // order (a palette colour the lexicon does not list is added); every other
  // colour word becomes an unknown colour; a route names one door per wall.
  Lexicon for_maze(const maze::Maze& maze) const;
  // This lexicon with more known words, negations and phrases ("phrase words"
  // → token): the constraint grammar's vocabulary (route_constraints.h), for
  // reading constraints only, never for an aligner's features.
  Lexicon with_vocabulary(const std::vector<std::string>& words, const std::vector<std::string>& negations,
                          const std::vector<std::pair<std::string, std::string>>& phrases) const;
  // Doors a whole route names: the maze's wall count.
  int walls() const { return walls_; }

  WordClass classify(std::string_view word) const;
  // A marker that names a wall rather than joining clauses: an ordinal or a
  // wall's name ("third", "wall_c", "top"), listed under "wall_markers". Which
  // wall it names is learned by the aligner, not looked up.
  bool is_wall_marker(std::string_view token) const;
  // False for lexicons from before wall markers.
  bool has_wall_markers() const { return !wall_markers_.empty(); }
  bool known(std::string_view word) const { return classify(word) != WordClass::kUnknown; }
  // The palette index of a maze colour (ColorDoor: 0, 1, 2 for green, blue, red); -1 otherwise.
  int color_index(std::string_view word) const;
  // "green, blue and red" (`last` joins the last two).
  std::string colors_text(std::string_view last = " and ") const;
  const std::vector<std::string>& colors() const { return colors_; }
  const std::vector<std::string>& unknown_colors() const { return unknown_colors_; }
  // Multi-word phrases and the single token each becomes ("after that" → "after_that").
  const std::vector<std::pair<std::vector<std::string>, std::string>>& phrases() const { return phrases_; }
  // Every known single word (no phrase tokens), sorted: the spelling corrector's dictionary.
  const std::vector<std::string>& dictionary() const { return dictionary_; }

 private:
  void index();

  std::vector<std::string> colors_, unknown_colors_, door_words_, markers_, wall_markers_, negations_, words_;
  std::vector<std::pair<std::vector<std::string>, std::string>> phrases_;  // longest first
  std::unordered_map<std::string, WordClass> classes_;
  std::vector<std::string> dictionary_;
  int version_ = 1;
  int walls_ = 2;
};

}  // namespace slgp::language
