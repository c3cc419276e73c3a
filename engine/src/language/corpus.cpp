#include "slgp/engine/language/corpus.h"

#include <algorithm>
#include <cassert>
#include <cctype>
#include <fstream>
#include <sstream>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::language {
namespace {

std::string trim(const std::string& s) {
  const size_t b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const size_t e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

// The slot names of a template in order ("{A} {door}" -> A, door).
std::vector<std::string> slot_names(const std::string& text, int line) {
  std::vector<std::string> names;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '}') throw Error(fmt::format("templates line {}: '}}' without '{{'", line));
    if (text[i] != '{') continue;
    const size_t close = text.find('}', i);
    if (close == std::string::npos) throw Error(fmt::format("templates line {}: '{{' without '}}'", line));
    names.push_back(text.substr(i + 1, close - i - 1));
    i = close;
  }
  return names;
}

// The wall of a colour slot ({A} → 0, {B} → 1, ...), or -1 for a vocabulary slot.
int wall_of_slot(const std::string& name) {
  return name.size() == 1 && name[0] >= 'A' && name[0] <= 'Z' ? name[0] - 'A' : -1;
}

const std::string& pick(const std::vector<std::string>& items, Rng& rng) {
  return items[rng.uniform_int(items.size())];
}

// Collapses runs of spaces, removes spaces before punctuation and at the ends.
std::string tidy(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == ' ' && (out.empty() || out.back() == ' ')) continue;
    if ((c == ',' || c == ';' || c == ':') && !out.empty() && out.back() == ' ') out.pop_back();
    out += c;
  }
  while (!out.empty() && (out.back() == ' ' || out.back() == ',')) out.pop_back();
  if (!out.empty() && out.front() == ',') out.erase(0, 1);
  return trim(out);
}

// Fills the slots; `doors[w]` is the string of wall w's slot, one per wall of
// the map. A vocabulary slot NAME may have a variant NAME@W for maps of W
// walls, used there instead ("at the top wall" is wall C of three walls but
// not of four).
std::string expand(const Template& t, const std::vector<std::string>& doors, const Corpus& corpus, Rng& rng) {
  std::string out;
  for (size_t i = 0; i < t.text.size(); ++i) {
    if (t.text[i] != '{') {
      out += t.text[i];
      continue;
    }
    const size_t close = t.text.find('}', i);
    const std::string name = t.text.substr(i + 1, close - i - 1);
    const int wall = wall_of_slot(name);
    if (wall >= 0)
      out += static_cast<size_t>(wall) < doors.size() ? doors[static_cast<size_t>(wall)] : std::string();
    else if (const auto variant = corpus.slots.find(fmt::format("{}@{}", name, doors.size())); variant != corpus.slots.end())
      out += pick(variant->second, rng);
    else
      out += pick(corpus.slots.at(name), rng);
    i = close;
  }
  return tidy(out);
}

// Word spans [begin, end) of lower-case ASCII letters.
std::vector<std::pair<size_t, size_t>> word_spans(const std::string& text) {
  std::vector<std::pair<size_t, size_t>> spans;
  for (size_t i = 0; i < text.size();) {
    if (!std::isalpha(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    size_t j = i;
    while (j < text.size() && std::isalpha(static_cast<unsigned char>(text[j]))) ++j;
    spans.emplace_back(i, j);
    i = j;
  }
  return spans;
}

std::string apply_case(const std::string& text, Rng& rng) {
  std::string out = text;
  const double u = rng.uniform();
  if (u < 0.5) return out;  // lower case
  if (u < 0.75) {           // Sentence case
    for (char& c : out) {
      if (std::isalpha(static_cast<unsigned char>(c))) {
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        break;
      }
    }
  } else if (u < 0.85) {  // UPPER CASE
    for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  } else if (u < 0.95) {  // Title Case
    bool start = true;
    for (char& c : out) {
      if (start && std::isalpha(static_cast<unsigned char>(c)))
        c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      start = c == ' ';
    }
  } else {  // rAnDoM case
    for (char& c : out) {
      if (rng.bernoulli(0.5)) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    }
  }
  return out;
}

}  // namespace

std::string_view split_name(Split split) { return split == Split::kTrain ? "train" : "heldout"; }

// `walls` is sorted and distinct, so naming as many walls as the map has and
// its last one means naming every wall (a one-wall map's whole route is {A},
// not a template for wall B or C alone).
bool Template::whole_route(int wall_count) const {
  return static_cast<int>(walls.size()) == wall_count && !walls.empty() && walls.back() == wall_count - 1;
}

bool Template::one_door(int wall_count) const {
  return wall_count > 1 && walls.size() == 1 && walls.front() < wall_count;
}

int Corpus::count(Split split) const {
  return static_cast<int>(
      std::count_if(templates.begin(), templates.end(), [&](const Template& t) { return t.split == split; }));
}

Corpus parse_corpus(const std::string& templates_text, const nlohmann::json& vocabulary) {
  Corpus corpus;
  corpus.templates_text = templates_text;
  corpus.vocabulary_json = vocabulary;
  if (!vocabulary.is_object()) throw Error("vocabulary: expected a JSON object of slot -> list of fillers");
  for (const auto& [name, fillers] : vocabulary.items()) {
    if (name == "comment") continue;
    if (!fillers.is_array() || fillers.empty()) {
      throw Error(fmt::format("vocabulary: slot '{}' must be a non-empty list of strings", name));
    }
    std::vector<std::string>& list = corpus.slots[name];
    for (const auto& f : fillers) {
      if (!f.is_string()) throw Error(fmt::format("vocabulary: slot '{}' holds a non-string", name));
      list.push_back(f.get<std::string>());
    }
  }
  std::istringstream in(templates_text);
  std::string line;
  int line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string content = trim(line);
    if (content.empty() || content[0] == '#') continue;
    const size_t bar1 = content.find('|');
    const size_t bar2 = bar1 == std::string::npos ? bar1 : content.find('|', bar1 + 1);
    if (bar2 == std::string::npos) {
      throw Error(fmt::format("templates line {}: expected 'SPLIT | FAMILY | TEMPLATE'", line_number));
    }
    Template t;
    t.id = static_cast<int>(corpus.templates.size());
    const std::string split = trim(content.substr(0, bar1));
    if (split == "train")
      t.split = Split::kTrain;
    else if (split == "heldout")
      t.split = Split::kHeldOut;
    else
      throw Error(fmt::format("templates line {}: split '{}' is neither train nor heldout", line_number, split));
    t.family = trim(content.substr(bar1 + 1, bar2 - bar1 - 1));
    t.text = trim(content.substr(bar2 + 1));
    const std::vector<std::string> names = slot_names(t.text, line_number);
    for (const std::string& n : names) {
      const int wall = wall_of_slot(n);
      if (wall < 0 && !corpus.slots.contains(n)) {
        throw Error(fmt::format("templates line {}: slot {{{}}} is not in the vocabulary", line_number, n));
      }
      if (wall >= 0 && std::find(t.walls.begin(), t.walls.end(), wall) == t.walls.end()) t.walls.push_back(wall);
    }
    std::sort(t.walls.begin(), t.walls.end());
    if (t.walls.empty()) {
      throw Error(fmt::format("templates line {}: a template needs a door colour slot ({{A}}, {{B}}, ...)",
                              line_number));
    }
    if (t.walls.size() > 1 && t.walls.back() != static_cast<int>(t.walls.size()) - 1) {
      throw Error(fmt::format("templates line {}: a template names one wall, or every wall from {{A}} up to its "
                              "last ({{A}} to {{{}}})",
                              line_number, maze::Maze::wall_name(t.walls.back())));
    }
    corpus.templates.push_back(std::move(t));
  }
  if (corpus.count(Split::kTrain) == 0) throw Error("templates: no train templates");
  return corpus;
}

Corpus load_corpus(const std::string& folder) {
  const std::string templates_path = folder + "/templates.txt", vocabulary_path = folder + "/vocabulary.json";
  std::ifstream t(templates_path), v(vocabulary_path);
  if (!t) throw Error(fmt::format("cannot open {}", templates_path));
  if (!v) throw Error(fmt::format("cannot open {}", vocabulary_path));
  std::stringstream text;
  text << t.rdbuf();
  nlohmann::json vocabulary;
  try {
    vocabulary = nlohmann::json::parse(v);
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{} is not valid JSON ({})", vocabulary_path, e.what()));
  }
  return parse_corpus(text.str(), vocabulary);
}

std::optional<std::string> make_typo(const std::string& word, const Lexicon& lexicon, Rng& rng) {
  if (word.size() < 3) return std::nullopt;
  for (int attempt = 0; attempt < 20; ++attempt) {
    std::string typo = word;
    const size_t i = rng.uniform_int(word.size());
    switch (rng.uniform_int(4)) {
      case 0:  // transposition
        if (i + 1 >= word.size() || word[i] == word[i + 1]) continue;
        std::swap(typo[i], typo[i + 1]);
        break;
      case 1:  // deletion (never below 3 letters: shorter words are not corrected)
        if (word.size() < 4) continue;
        typo.erase(i, 1);
        break;
      case 2:  // duplication
        typo.insert(i, 1, word[i]);
        break;
      default: {  // a neighbouring key
        const std::string keys = keyboard_neighbours(word[i]);
        if (keys.empty()) continue;
        typo[i] = keys[rng.uniform_int(keys.size())];
        break;
      }
    }
    if (typo == word || lexicon.known(typo)) continue;
    if (correct_spelling(typo, lexicon) == word) return typo;
  }
  return std::nullopt;
}

Instruction realize(const Template& t, const std::vector<int>& colors, const maze::Maze& maze, const Corpus& corpus,
                    const NoiseConfig& noise, const Lexicon& lexicon, Rng& rng) {
  assert(static_cast<int>(colors.size()) == maze.wall_count());
  Instruction in;
  in.template_id = t.id;
  in.family = t.family;
  in.split = t.split;
  in.one_door = t.one_door(maze.wall_count());
  in.wall = in.one_door ? t.walls.front() : -1;
  in.colors.assign(colors.size(), -1);
  std::vector<std::string> doors(colors.size());
  for (const int w : t.walls) {
    const auto k = static_cast<size_t>(w);
    in.colors[k] = colors[k];
    doors[k] = lexicon.colors().at(static_cast<size_t>(colors[k]));
  }
  if (!in.one_door) {
    std::vector<int> slots(colors.size());
    for (size_t w = 0; w < colors.size(); ++w) slots[w] = maze.slot_with_color(static_cast<int>(w), colors[w]);
    in.route = maze.route_id(slots);
  }
  std::string text = expand(t, doors, corpus, rng);
  if (text.empty()) text = doors[static_cast<size_t>(t.walls.front())];
  // Typos in distinct words.
  if (noise.typo_probability > 0 && rng.bernoulli(noise.typo_probability)) {
    const int wanted = 1 + static_cast<int>(rng.uniform_int(static_cast<uint64_t>(std::max(1, noise.max_typos))));
    auto spans = word_spans(text);
    for (size_t k = spans.size(); k > 1; --k) std::swap(spans[k - 1], spans[rng.uniform_int(k)]);
    std::string typed = text;
    std::vector<std::pair<std::pair<size_t, size_t>, std::string>> edits;
    for (const auto& span : spans) {
      if (static_cast<int>(edits.size()) >= wanted) break;
      const std::string word = text.substr(span.first, span.second - span.first);
      if (auto typo = make_typo(word, lexicon, rng)) edits.emplace_back(span, *typo);
    }
    std::sort(edits.begin(), edits.end(), [](const auto& x, const auto& y) { return x.first.first > y.first.first; });
    for (const auto& [span, typo] : edits) typed.replace(span.first, span.second - span.first, typo);
    text = typed;
    in.typos = static_cast<int>(edits.size());
  }
  if (noise.vary_case) text = apply_case(text, rng);
  if (noise.punctuation) {
    if (rng.bernoulli(0.1)) {
      const auto spans = word_spans(text);
      if (spans.size() > 2) text.insert(spans[1 + rng.uniform_int(spans.size() - 2)].second, 1, ',');
    }
    const double u = rng.uniform();
    if (u < 0.4)
      text += ".";
    else if (u < 0.5)
      text += "!";
  }
  if (noise.extra_spaces) {
    if (rng.bernoulli(0.15)) {
      const size_t space = text.find(' ', rng.uniform_int(text.size()));
      if (space != std::string::npos) text.insert(space, 1 + rng.uniform_int(2), ' ');
    }
    if (rng.bernoulli(0.1)) text = "  " + text;
    if (rng.bernoulli(0.1)) text += "   ";
  }
  in.text = text;
  return in;
}

std::vector<Instruction> generate_instructions(const Corpus& corpus, Split split, int draws, const NoiseConfig& noise,
                                               const Lexicon& lexicon, uint64_t seed, const maze::Maze& maze,
                                               int one_door_draws) {
  std::vector<Instruction> out;
  uint64_t item = 0;
  const int walls = maze.wall_count();
  if (one_door_draws < 0) one_door_draws = draws;
  auto realize_draws = [&](const Template& t, const std::vector<int>& colors) {
    const int n = t.walls.size() == 1 ? one_door_draws : draws;  // one door: one-door or a one-wall map's route
    for (int d = 0; d < n; ++d) {
      Rng rng = Rng::stream(seed, item++);
      out.push_back(realize(t, colors, maze, corpus, noise, lexicon, rng));
    }
  };
  for (const Template& t : corpus.templates) {
    if (t.split != split) continue;
    if (t.whole_route(walls)) {
      for (int route = 0; route < maze.route_count(); ++route) realize_draws(t, maze.route_colors(route));
    } else if (t.one_door(walls)) {
      // The wall's door colours in palette order.
      std::vector<int> wall_colors;
      for (const maze::Door& door : maze.walls()[static_cast<size_t>(t.walls.front())].doors)
        wall_colors.push_back(door.color);
      std::sort(wall_colors.begin(), wall_colors.end());
      for (const int color : wall_colors) {
        std::vector<int> colors(static_cast<size_t>(walls), -1);
        colors[static_cast<size_t>(t.walls.front())] = color;
        realize_draws(t, colors);
      }
    }
  }
  return out;
}

std::vector<NegativeInstruction> negative_instructions(const Corpus& corpus, const Lexicon& lexicon, int per_kind,
                                                       uint64_t seed, const maze::Maze& maze) {
  std::vector<NegativeInstruction> out;
  const int walls = maze.wall_count();
  std::vector<const Template*> whole, with_doors, partial;
  for (const Template& t : corpus.templates) {
    // Two or more walls named, but fewer than the maze has: too few doors.
    if (t.walls.size() >= 2 && static_cast<int>(t.walls.size()) < walls) partial.push_back(&t);
    if (!t.whole_route(walls)) continue;
    whole.push_back(&t);
    // Templates whose every colour is followed by a door noun, for "a door without a colour".
    bool doors = true;
    for (const int w : t.walls) {
      doors = doors && t.text.find("{" + maze::Maze::wall_name(w) + "} {door}") != std::string::npos;
    }
    if (doors && walls > 1) with_doors.push_back(&t);
  }
  if (whole.empty()) throw Error(fmt::format("the corpus has no template naming all {} walls of {}", walls, maze.name()));
  const auto& colors = lexicon.colors();
  const auto& others = lexicon.unknown_colors();
  for (int k = 0; k < per_kind; ++k) {
    Rng rng = Rng::stream(seed, static_cast<uint64_t>(k));
    const Template& t = *whole[rng.uniform_int(whole.size())];
    std::vector<std::string> doors(static_cast<size_t>(walls));
    for (std::string& door : doors) door = pick(colors, rng);
    const std::string extra = pick(colors, rng);
    const std::string other = pick(others, rng);
    // An unknown colour at one wall.
    std::vector<std::string> with_other = doors;
    with_other[rng.uniform_int(with_other.size())] = other;
    out.push_back({expand(t, with_other, corpus, rng), Rejection::kUnknownColor});
    // A door more than walls.
    out.push_back({expand(t, doors, corpus, rng) + ", " + pick(corpus.slots.at("then"), rng) + " " +
                       pick(corpus.slots.at("go_through"), rng) + " the " + extra + " " +
                       pick(corpus.slots.at("door"), rng),
                   Rejection::kTooManyDoors});
    // No colour at all (a template that is nothing but its colours, "{A}" on one wall, leaves nothing to try).
    if (std::string none = expand(t, std::vector<std::string>(doors.size()), corpus, rng); !none.empty())
      out.push_back({std::move(none), Rejection::kNoDoor});
    // Doors, one without its colour.
    if (!with_doors.empty()) {
      const Template& w = *with_doors[rng.uniform_int(with_doors.size())];
      std::vector<std::string> missing = doors;
      missing[rng.uniform_int(missing.size())].clear();
      out.push_back({expand(w, missing, corpus, rng), Rejection::kColorlessDoor});
    }
    // Fewer doors than walls, on a maze of three walls or more.
    if (!partial.empty()) {
      const Template& p = *partial[rng.uniform_int(partial.size())];
      out.push_back({expand(p, doors, corpus, rng), Rejection::kTooFewDoors});
    }
    // Constraints that forbid a door the instruction also asks for, or
    // every door there is (route_constraints.h).
    // A route of the map: each wall's drawn colour where the wall has it, else its first door's.
    std::vector<std::string> route_doors = doors;
    const std::vector<std::string>& palette = maze.palette();
    for (int w = 0; w < walls; ++w) {
      const auto at = std::find(palette.begin(), palette.end(), doors[static_cast<size_t>(w)]);
      const int color = at == palette.end() ? -1 : static_cast<int>(at - palette.begin());
      if (color < 0 || maze.slot_with_color(w, color) < 0) {
        route_doors[static_cast<size_t>(w)] = palette[static_cast<size_t>(maze.door(w, 0).color)];
      }
    }
    std::string route;
    for (size_t k = 0; k < route_doors.size(); ++k) {
      route += fmt::format("{}the {} door", k ? " then " : "", route_doors[k]);
    }
    std::string every;
    for (size_t k = 0; k < palette.size(); ++k) {
      every += fmt::format("{}{}", k == 0 ? "" : (k + 1 == palette.size() ? " or the " : ", the "), palette[k]);
    }
    static const char* const kContradictions[] = {"go through {0}, but avoid the {1} door",
                                                  "take {0} and never the {1} one",
                                                  "{0}; do not use the {1} door",
                                                  "take {0}, skip the {1} door",
                                                  "do not take the {2} door"};
    const size_t kind = rng.uniform_int(std::size(kContradictions));
    out.push_back({fmt::format(fmt::runtime(kContradictions[kind]), route, route_doors.front(), every),
                   kind + 1 == std::size(kContradictions) ? Rejection::kEmptySet : Rejection::kContradiction});
    // Gibberish: random letters, 2-6 words of 5-9 letters.
    std::string gibberish;
    const int words = 2 + static_cast<int>(rng.uniform_int(5));
    for (int w = 0; w < words; ++w) {
      const int length = 5 + static_cast<int>(rng.uniform_int(5));
      if (w) gibberish += ' ';
      for (int i = 0; i < length; ++i) gibberish += static_cast<char>('a' + rng.uniform_int(26));
    }
    out.push_back({gibberish, Rejection::kGibberish});
  }
  // Fixed cases of bad input.
  out.push_back({"", Rejection::kEmpty});
  out.push_back({"   \t  ", Rejection::kEmpty});
  out.push_back({"?!...", Rejection::kEmpty});
  out.push_back({"go through the \xff green door", Rejection::kInvalidUtf8});
  out.push_back({"green \xc3\x28 then blue", Rejection::kInvalidUtf8});
  out.push_back({"green\x01 then blue", Rejection::kControlCharacter});
  out.push_back({std::string(2000, 'a'), Rejection::kTooLong});
  out.push_back({"lorem ipsum dolor sit amet", Rejection::kGibberish});
  out.push_back({"go to the goal", Rejection::kNoDoor});
  return out;
}

}  // namespace slgp::language
