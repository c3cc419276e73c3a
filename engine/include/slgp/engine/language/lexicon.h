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

namespace slgp::language {

// Classes in order of precedence: a word listed in two classes takes the first.
enum class WordClass { kUnknown, kColor, kUnknownColor, kNegation, kDoor, kMarker, kWord };

class Lexicon {
 public:
  Lexicon() = default;
  // Throws slgp::Error naming a missing or mistyped field, or colours that are
  // not the maze's green, blue, red in that order.
  static Lexicon from_json(const nlohmann::json& json);
  static Lexicon load_file(const std::string& path);
  nlohmann::json to_json() const;

  WordClass classify(std::string_view word) const;
  bool known(std::string_view word) const { return classify(word) != WordClass::kUnknown; }
  // 0, 1, 2 for green, blue, red (colordoor order); -1 otherwise.
  int color_index(std::string_view word) const;
  const std::vector<std::string>& colors() const { return colors_; }
  const std::vector<std::string>& unknown_colors() const { return unknown_colors_; }
  // Multi-word phrases and the single token each becomes ("after that" → "after_that").
  const std::vector<std::pair<std::vector<std::string>, std::string>>& phrases() const { return phrases_; }
  // Every known single word (no phrase tokens), sorted: the spelling corrector's dictionary.
  const std::vector<std::string>& dictionary() const { return dictionary_; }

 private:
  void index();

  std::vector<std::string> colors_, unknown_colors_, door_words_, markers_, negations_, words_;
  std::vector<std::pair<std::vector<std::string>, std::string>> phrases_;  // longest first
  std::unordered_map<std::string, WordClass> classes_;
  std::vector<std::string> dictionary_;
  int version_ = 1;
};

}  // namespace slgp::language
