#include "slgp/engine/language/lexicon.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/json_number.h"

namespace slgp::language {
namespace {

std::vector<std::string> string_list(const nlohmann::json& json, const char* field) {
  if (!json.contains(field) || !json.at(field).is_array()) {
    throw Error(fmt::format("lexicon: field '{}' is missing or not a list of words", field));
  }
  std::vector<std::string> words;
  for (const auto& item : json.at(field)) {
    if (!item.is_string() || item.get<std::string>().empty()) {
      throw Error(fmt::format("lexicon: field '{}' holds something that is not a word", field));
    }
    words.push_back(item.get<std::string>());
  }
  return words;
}

std::vector<std::string> split_words(const std::string& text) {
  std::vector<std::string> words;
  std::istringstream in(text);
  std::string word;
  while (in >> word) words.push_back(word);
  return words;
}

}  // namespace

Lexicon Lexicon::from_json(const nlohmann::json& json) {
  if (!json.is_object()) throw Error("lexicon: expected a JSON object");
  Lexicon lexicon;
  lexicon.version_ = json.contains("version") ? json_count(json.at("version"), "lexicon version") : 1;
  lexicon.colors_ = string_list(json, "colors");
  lexicon.unknown_colors_ = string_list(json, "unknown_colors");
  lexicon.door_words_ = string_list(json, "door_words");
  lexicon.markers_ = string_list(json, "markers");
  lexicon.negations_ = string_list(json, "negations");
  if (json.contains("wall_markers")) {
    lexicon.wall_markers_ = string_list(json, "wall_markers");
    for (const std::string& w : lexicon.wall_markers_) {
      if (std::find(lexicon.markers_.begin(), lexicon.markers_.end(), w) == lexicon.markers_.end()) {
        throw Error(fmt::format("lexicon: wall marker '{}' is not listed under 'markers'", w));
      }
    }
  }
  lexicon.words_ = string_list(json, "words");
  if (lexicon.colors_.empty()) throw Error("lexicon: 'colors' must list the maze's door colours");
  for (size_t i = 0; i < lexicon.colors_.size(); ++i) {
    if (std::find(lexicon.colors_.begin(), lexicon.colors_.begin() + static_cast<std::ptrdiff_t>(i),
                  lexicon.colors_[i]) != lexicon.colors_.begin() + static_cast<std::ptrdiff_t>(i)) {
      throw Error(fmt::format("lexicon: colour '{}' is listed twice", lexicon.colors_[i]));
    }
  }
  lexicon.walls_ = json.contains("walls") ? json_count(json.at("walls"), "lexicon walls") : 2;
  if (lexicon.walls_ < 1) throw Error("lexicon: 'walls' must be at least 1");
  if (json.contains("phrases")) {
    if (!json.at("phrases").is_object()) throw Error("lexicon: 'phrases' must map phrases to tokens");
    for (const auto& [phrase, token] : json.at("phrases").items()) {
      if (!token.is_string()) throw Error(fmt::format("lexicon: phrase '{}' must map to a token", phrase));
      std::vector<std::string> words = split_words(phrase);
      if (words.size() < 2) throw Error(fmt::format("lexicon: phrase '{}' needs at least two words", phrase));
      lexicon.phrases_.emplace_back(std::move(words), token.get<std::string>());
    }
  }
  lexicon.index();
  return lexicon;
}

Lexicon Lexicon::load_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("cannot open the lexicon {}", path));
  try {
    return from_json(nlohmann::json::parse(in));
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{} is not valid JSON ({})", path, e.what()));
  }
}

nlohmann::json Lexicon::to_json() const {
  nlohmann::json phrases = nlohmann::json::object();
  for (const auto& [words, token] : phrases_) {
    std::string phrase;
    for (const std::string& w : words) phrase += (phrase.empty() ? "" : " ") + w;
    phrases[phrase] = token;
  }
  return {{"version", version_},       {"colors", colors_},  {"unknown_colors", unknown_colors_},
          {"door_words", door_words_}, {"phrases", phrases}, {"markers", markers_},
          {"negations", negations_},   {"words", words_},    {"walls", walls_},
          {"wall_markers", wall_markers_}};
}

Lexicon Lexicon::for_maze(const maze::Maze& maze) const {
  Lexicon lexicon = *this;
  lexicon.colors_ = maze.palette();
  lexicon.unknown_colors_.clear();
  for (const std::vector<std::string>* list : {&colors_, &unknown_colors_}) {
    for (const std::string& word : *list) {
      if (std::find(lexicon.colors_.begin(), lexicon.colors_.end(), word) == lexicon.colors_.end()) {
        lexicon.unknown_colors_.push_back(word);
      }
    }
  }
  lexicon.walls_ = maze.wall_count();
  lexicon.index();
  return lexicon;
}

Lexicon Lexicon::with_vocabulary(const std::vector<std::string>& words, const std::vector<std::string>& negations,
                                 const std::vector<std::pair<std::string, std::string>>& phrases) const {
  Lexicon lexicon = *this;
  lexicon.words_.insert(lexicon.words_.end(), words.begin(), words.end());
  lexicon.negations_.insert(lexicon.negations_.end(), negations.begin(), negations.end());
  for (const auto& [phrase, token] : phrases) lexicon.phrases_.emplace_back(split_words(phrase), token);
  lexicon.index();
  return lexicon;
}

bool Lexicon::is_wall_marker(std::string_view token) const {
  return std::find(wall_markers_.begin(), wall_markers_.end(), token) != wall_markers_.end();
}

std::string Lexicon::colors_text(std::string_view last) const {
  std::string text;
  for (size_t i = 0; i < colors_.size(); ++i) {
    if (i > 0) text += i + 1 == colors_.size() ? std::string(last) : std::string(", ");
    text += colors_[i];
  }
  return text;
}

void Lexicon::index() {
  classes_.clear();
  // Insert in reverse precedence so that earlier classes overwrite later ones.
  const std::pair<const std::vector<std::string>*, WordClass> lists[] = {{&words_, WordClass::kWord},
                                                                         {&markers_, WordClass::kMarker},
                                                                         {&door_words_, WordClass::kDoor},
                                                                         {&negations_, WordClass::kNegation},
                                                                         {&unknown_colors_, WordClass::kUnknownColor},
                                                                         {&colors_, WordClass::kColor}};
  for (const auto& [list, word_class] : lists) {
    for (const std::string& w : *list) classes_[w] = word_class;
  }
  dictionary_.clear();
  for (const auto& [word, word_class] : classes_) {
    if (word.find('_') == std::string::npos) dictionary_.push_back(word);
  }
  std::sort(dictionary_.begin(), dictionary_.end());
  for (const auto& [words, token] : phrases_) {
    if (!classes_.contains(token)) classes_[token] = WordClass::kWord;
  }
  std::stable_sort(phrases_.begin(), phrases_.end(),
                   [](const auto& a, const auto& b) { return a.first.size() > b.first.size(); });
}

WordClass Lexicon::classify(std::string_view word) const {
  const auto it = classes_.find(std::string(word));
  return it == classes_.end() ? WordClass::kUnknown : it->second;
}

int Lexicon::color_index(std::string_view word) const {
  for (size_t i = 0; i < colors_.size(); ++i) {
    if (colors_[i] == word) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace slgp::language
