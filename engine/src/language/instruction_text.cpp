#include "slgp/engine/language/instruction_text.h"

#include <algorithm>
#include <cstdint>
#include <variant>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/text.h"

namespace slgp::language {
namespace {

constexpr size_t kMaxCorrectableLength = 32;

bool is_control(char32_t cp) { return cp < 0x20 || cp == 0x7F || (cp >= 0x80 && cp < 0xA0); }

// Non-ASCII code points that separate words: no-break space, general
// punctuation (dashes, quotes, ellipsis), CJK punctuation, full-width ASCII punctuation.
bool is_unicode_separator(char32_t cp) {
  return cp == 0xA0 || (cp >= 0x2000 && cp <= 0x206F) || (cp >= 0x3000 && cp <= 0x303F) ||
         (cp >= 0xFF00 && cp <= 0xFF0F) || (cp >= 0xFF1A && cp <= 0xFF20) || cp == 0xFEFF;
}

bool is_apostrophe(char32_t cp) { return cp == '\'' || cp == 0x2019 || cp == 0x2018; }

std::string quoted_list(const std::vector<std::string>& words, size_t at_most = 5) {
  std::vector<std::string> shown;
  for (size_t i = 0; i < words.size() && i < at_most; ++i) shown.push_back("'" + words[i] + "'");
  std::string text = fmt::format("{}", fmt::join(shown, ", "));
  if (words.size() > at_most) text += fmt::format(" and {} more", words.size() - at_most);
  return text;
}

Analysis reject(Analysis a, Rejection rejection, std::string reason) {
  a.rejection = rejection;
  a.reason = std::move(reason);
  return a;
}

}  // namespace

std::string_view rejection_code(Rejection rejection) {
  switch (rejection) {
    case Rejection::kNone:
      return "none";
    case Rejection::kEmpty:
      return "empty";
    case Rejection::kTooLong:
      return "too_long";
    case Rejection::kInvalidUtf8:
      return "invalid_utf8";
    case Rejection::kControlCharacter:
      return "control_character";
    case Rejection::kGibberish:
      return "gibberish";
    case Rejection::kUnknownColor:
      return "unknown_color";
    case Rejection::kNegation:
      return "negation";
    case Rejection::kNoDoor:
      return "no_door";
    case Rejection::kTooManyDoors:
      return "too_many_doors";
    case Rejection::kColorlessDoor:
      return "colorless_door";
    case Rejection::kTooFewDoors:
      return "too_few_doors";
    case Rejection::kNoMatch:
      return "no_match";
    case Rejection::kInconsistent:
      return "inconsistent";
    case Rejection::kAmbiguousWall:
      return "ambiguous_wall";
    case Rejection::kNoSuchDoor:
      return "no_such_door";
    case Rejection::kContradiction:
      return "contradiction";
    case Rejection::kEmptySet:
      return "empty_set";
  }
  return "unknown";
}

std::string printable_text(std::string_view text, size_t max_bytes) {
  std::string out;
  size_t i = 0;
  while (i < text.size() && out.size() < max_bytes) {
    char32_t cp = 0;
    const size_t n = slgp::text::decode_utf8_at(text, i, cp);
    if (n == 0 || is_control(cp)) {
      for (size_t k = 0; k < std::max<size_t>(n, 1); ++k) {
        out += fmt::format("\\x{:02X}", static_cast<uint8_t>(text[i + k]));
      }
      i += std::max<size_t>(n, 1);
    } else {
      out.append(text.substr(i, n));
      i += n;
    }
  }
  if (i < text.size()) out += fmt::format("... ({} bytes in all)", text.size());
  return out;
}

const char* keyboard_neighbours(char c) {
  static const char* const kRows[26] = {
      "qwsz", "vghn", "xdfv", "serfcx", "wsdr", "drtgvc", "ftyhbv", "gyujnb", "ujko", "huikmn", "jiolm", "kop",  "njk",
      "bhjm", "iklp", "ol",   "wa",     "edft", "awedxz", "rfgy",   "yhji",   "cfgb", "qase",   "zsdc",  "tghu", "asx"};
  return c >= 'a' && c <= 'z' ? kRows[c - 'a'] : "";
}

namespace {

bool neighbours(char a, char b) { return std::string_view(keyboard_neighbours(a)).find(b) != std::string_view::npos; }

// How plausible the single edit from `intended` to `typed` is as a typing
// slip: 1 for an arbitrary edit, 0.5 for the common ones (swapped letters, a
// neighbouring key, a doubled or an undoubled letter). Both words are at
// edit distance 1.
double slip_cost(std::string_view typed, std::string_view intended) {
  size_t i = 0;
  while (i < typed.size() && i < intended.size() && typed[i] == intended[i]) ++i;
  if (typed.size() == intended.size()) {
    if (i + 1 < typed.size() && typed[i] == intended[i + 1] && typed[i + 1] == intended[i]) return 0.5;
    return neighbours(intended[i], typed[i]) ? 0.5 : 1.0;
  }
  if (typed.size() == intended.size() + 1) {  // an extra letter typed at i
    const bool doubled = (i > 0 && typed[i] == typed[i - 1]) || (i + 1 < typed.size() && typed[i] == typed[i + 1]);
    return doubled ? 0.5 : 1.0;
  }
  // A letter of `intended` missing at i.
  const bool undoubled =
      (i > 0 && intended[i] == intended[i - 1]) || (i + 1 < intended.size() && intended[i] == intended[i + 1]);
  return undoubled ? 0.5 : 1.0;
}

}  // namespace

std::optional<std::string> correct_spelling(std::string_view word, const Lexicon& lexicon) {
  if (word.size() < 3 || word.size() > kMaxCorrectableLength || lexicon.known(word)) return std::nullopt;
  std::optional<std::string> found;
  double best = 2.0;
  bool tied = false;
  for (const std::string& candidate : lexicon.dictionary()) {
    if (candidate.size() < 3 || edit_distance(word, candidate, 1) != 1) continue;
    const double cost = slip_cost(word, candidate);
    if (cost < best) {
      best = cost;
      found = candidate;
      tied = false;
    } else if (cost == best) {
      tied = true;
    }
  }
  if (tied) return std::nullopt;  // equally plausible corrections: leave the word unknown
  return found;
}

namespace {

// Why an instruction is refused.
struct Refusal {
  Rejection rejection;
  std::string reason;
};

// The lower-case words of a valid UTF-8 text: ASCII letters and digits, and
// non-ASCII letters as they are; apostrophes vanish, anything else separates.
struct Words {
  std::vector<std::string> words;
  std::vector<bool> pause_after;  // per word: a clause mark (, ; : . ! ?) follows it before the next word
};

bool is_clause_mark(char c) { return c == ',' || c == ';' || c == ':' || c == '.' || c == '!' || c == '?'; }

std::variant<Words, Refusal> split_words(std::string_view text) {
  Words split;
  std::vector<std::string>& words = split.words;
  std::string word;
  auto flush = [&] {
    if (!word.empty()) {
      words.push_back(std::move(word));
      split.pause_after.push_back(false);
    }
    word.clear();
  };
  for (size_t i = 0; i < text.size();) {
    char32_t cp = 0;
    const size_t n = slgp::text::decode_utf8_at(text, i, cp);
    if (is_control(cp)) {
      if (cp == '\t' || cp == '\n' || cp == '\r') {
        flush();
        i += n;
        continue;
      }
      return Refusal{Rejection::kControlCharacter,
                     fmt::format("the instruction contains the control character U+{:04X} at byte {}",
                                 static_cast<uint32_t>(cp), i)};
    }
    if (cp < 0x80) {
      const char c = static_cast<char>(cp);
      if (c >= 'A' && c <= 'Z')
        word += static_cast<char>(c - 'A' + 'a');
      else if ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'))
        word += c;
      else if (!is_apostrophe(cp)) {
        flush();
        if (is_clause_mark(c) && !split.pause_after.empty()) split.pause_after.back() = true;
      }
    } else if (is_unicode_separator(cp) && !is_apostrophe(cp)) {
      flush();
    } else if (!is_apostrophe(cp)) {
      word.append(text.substr(i, n));
    }
    i += n;
  }
  flush();
  return split;
}

// Spelling correction, then phrase joining (so "aftr that" still becomes "after_that").
void tokenize(Words& split, const Lexicon& lexicon, Analysis& a) {
  std::vector<Token> corrected;
  for (size_t i = 0; i < split.words.size(); ++i) {
    std::string& w = split.words[i];
    Token t;
    t.typed = w;
    t.pause_after = split.pause_after[i];
    if (auto fix = correct_spelling(w, lexicon)) {
      a.corrections.emplace_back(w, *fix);
      t.text = *fix;
      t.corrected = true;
    } else {
      t.text = w;
    }
    corrected.push_back(std::move(t));
  }
  for (size_t i = 0; i < corrected.size();) {
    bool joined = false;
    for (const auto& [phrase, token] : lexicon.phrases()) {
      if (i + phrase.size() > corrected.size()) continue;
      bool same = true;
      for (size_t k = 0; k < phrase.size() && same; ++k) same = corrected[i + k].text == phrase[k];
      if (!same) continue;
      Token t;
      t.text = token;
      for (size_t k = 0; k < phrase.size(); ++k) {
        t.typed += (k ? " " : "") + corrected[i + k].typed;
        t.corrected = t.corrected || corrected[i + k].corrected;
      }
      t.pause_after = corrected[i + phrase.size() - 1].pause_after;
      a.tokens.push_back(std::move(t));
      i += phrase.size();
      joined = true;
      break;
    }
    if (!joined) a.tokens.push_back(std::move(corrected[i++]));
  }
}

// Classifies every token and collects the colours, negations and unknown
// words; returns how many tokens are known.
int classify_tokens(const Lexicon& lexicon, Analysis& a) {
  int known = 0;
  for (Token& t : a.tokens) {
    t.word_class = lexicon.classify(t.text);
    switch (t.word_class) {
      case WordClass::kUnknown:
        a.unknown_words.push_back(t.text);
        break;
      case WordClass::kColor:
        a.colors.push_back(lexicon.color_index(t.text));
        break;
      case WordClass::kUnknownColor:
        a.unknown_colors.push_back(t.text);
        break;
      case WordClass::kNegation:
        a.negations.push_back(t.text);
        break;
      case WordClass::kDoor:
        ++a.door_mentions;
        break;
      case WordClass::kMarker:
      case WordClass::kWord:
        break;
    }
    known += t.word_class != WordClass::kUnknown;
  }
  return known;
}

// Whether the classified words can name a route: known words, the maze's
// colours, no negation, one door or one door per wall.
std::optional<Refusal> check_route_words(const Analysis& a, int known, const Lexicon& lexicon) {
  const int unknown = static_cast<int>(a.unknown_words.size());
  const std::string doors = lexicon.colors_text();
  if (known == 0) {
    return Refusal{Rejection::kGibberish,
                   fmt::format("none of the words is known ({}); describe a route such as 'go through the "
                               "{} door then the {} door'",
                               quoted_list(a.unknown_words), lexicon.colors().front(),
                               lexicon.colors()[std::min<size_t>(1, lexicon.colors().size() - 1)])};
  }
  if (unknown > known) {
    return Refusal{Rejection::kGibberish, fmt::format("most words are unknown ({} of {}: {})", unknown,
                                                      a.tokens.size(), quoted_list(a.unknown_words))};
  }
  if (!a.unknown_colors.empty()) {
    return Refusal{Rejection::kUnknownColor,
                   fmt::format("{} {} not a door colour here; the doors are {}", quoted_list(a.unknown_colors),
                               a.unknown_colors.size() == 1 ? "is" : "are", doors)};
  }
  if (!a.negations.empty()) {
    return Refusal{Rejection::kNegation, fmt::format("{} asks to avoid or replace something; say which doors to "
                                                     "take instead",
                                                     quoted_list(a.negations))};
  }
  if (a.colors.empty()) {
    return Refusal{Rejection::kNoDoor,
                   a.unknown_words.empty()
                       ? fmt::format("no door colour is named; say which doors to take ({})",
                                     lexicon.colors_text(" or "))
                       : fmt::format("no door colour is named (unknown words: {}); the doors are {}",
                                     quoted_list(a.unknown_words), doors)};
  }
  const int named = static_cast<int>(a.colors.size()), walls = lexicon.walls();
  const std::string walls_text = walls == 2 ? std::string("the two walls") : fmt::format("the {} walls", walls);
  if (named > walls) {
    return Refusal{Rejection::kTooManyDoors,
                   fmt::format("{} doors are named; a route goes through one door in each of {}", named, walls_text)};
  }
  if (named < walls && a.door_mentions > named) {
    return Refusal{Rejection::kColorlessDoor,
                   fmt::format("{} doors are mentioned but only {} recognised{}; the doors are {}", a.door_mentions,
                               named == 1 ? std::string("one colour is") : fmt::format("{} colours are", named),
                               a.unknown_words.empty()
                                   ? std::string()
                                   : fmt::format(" (unknown words: {})", quoted_list(a.unknown_words)),
                               doors)};
  }
  if (named > 1 && named < walls) {
    return Refusal{Rejection::kTooFewDoors,
                   fmt::format("{} doors are named; a route goes through one door in each of {}: name all {}, or "
                               "one door and its wall",
                               named, walls_text, walls)};
  }
  return std::nullopt;
}

}  // namespace

Analysis analyze_instruction(std::string_view text, const Lexicon& lexicon, const TextLimits& limits) {
  Analysis a;
  if (text.size() > limits.max_bytes) {
    return reject(
        std::move(a), Rejection::kTooLong,
        fmt::format("the instruction is {} bytes long; at most {} bytes are accepted", text.size(), limits.max_bytes));
  }
  if (const auto bad = find_invalid_utf8(text)) {
    return reject(std::move(a), Rejection::kInvalidUtf8,
                  fmt::format("the instruction is not valid UTF-8 (byte 0x{:02X} at offset {})",
                              static_cast<uint8_t>(text[*bad]), *bad));
  }
  auto split = split_words(text);
  if (auto* refusal = std::get_if<Refusal>(&split)) return reject(std::move(a), refusal->rejection, refusal->reason);
  Words& split_text = std::get<Words>(split);
  const std::vector<std::string>& words = split_text.words;
  if (words.empty()) {
    return reject(std::move(a), Rejection::kEmpty,
                  text.empty() ? "the instruction is empty" : "the instruction contains no words");
  }
  if (words.size() > limits.max_words) {
    return reject(std::move(a), Rejection::kTooLong,
                  fmt::format("the instruction has {} words; at most {} are accepted", words.size(), limits.max_words));
  }
  tokenize(split_text, lexicon, a);
  const int known = classify_tokens(lexicon, a);
  if (auto refusal = check_route_words(a, known, lexicon)) return reject(std::move(a), refusal->rejection, refusal->reason);
  return a;
}

}  // namespace slgp::language
