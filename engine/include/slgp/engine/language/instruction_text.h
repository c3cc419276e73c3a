// From raw instruction bytes to analysed tokens: input checks (length,
// UTF-8, control characters), tokenisation, spelling correction against the
// lexicon, phrase joining, and the lexical facts the matcher's rejections
// rest on (colours named, unknown colours, door nouns, negations, unknown
// words). Pure functions of the text and the lexicon; no learning here.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "slgp/engine/language/lexicon.h"
#include "slgp/engine/text.h"

namespace slgp::language {

// Why an instruction was not matched to a route. kNone: matched.
enum class Rejection {
  kNone,
  kEmpty,             // no words at all
  kTooLong,           // over TextLimits
  kInvalidUtf8,       // not valid UTF-8
  kControlCharacter,  // a control character other than tab / newline / carriage return
  kGibberish,         // no known word, or mostly unknown words
  kUnknownColor,      // a colour the maze does not have ("purple")
  kNegation,          // "not", "avoid", "instead": constraints this product cannot follow
  kNoDoor,            // no door colour named
  kTooManyDoors,      // more colours than walls: a route has one door per wall
  kColorlessDoor,     // more doors mentioned than colours recognised
  kTooFewDoors,       // more than one colour but fewer than walls: name every wall's door, or one door
  kNoMatch,           // the aligner's signature is too far from every prototype
  kInconsistent,      // the nearest prototype's doors are not the colours named
  kAmbiguousWall,     // one door named, but the wall head is not sure at which wall
  kNoSuchDoor,        // a door or wall the map does not have ("the middle door" of two, "the third wall" of two)
  kContradiction,     // the doors asked for are forbidden too ("red then red, but avoid red")
  kEmptySet,          // no route of the map satisfies every constraint ("avoid green, blue and red")
};
// Stable lower-case names for JSON and tests ("unknown_color", ...).
std::string_view rejection_code(Rejection rejection);

struct TextLimits {
  size_t max_bytes = 1000;  // longer input is rejected before it is read further
  size_t max_words = 100;   // tokens after splitting
};

struct Token {
  std::string text;   // lower-case, spelling-corrected; a joined phrase is one token ("after_that")
  std::string typed;  // the word as typed (lower-case); phrase words joined by spaces
  WordClass word_class = WordClass::kUnknown;
  bool corrected = false;
  bool pause_after = false;  // a clause mark (, ; : . ! ?) follows it (the constraint grammar's clauses)
};

struct Analysis {
  std::vector<Token> tokens;
  std::vector<int> colors;  // palette index (ColorDoor: 0 green, 1 blue, 2 red) of each colour named, in order
  std::vector<std::string> unknown_colors, negations, unknown_words;
  std::vector<std::pair<std::string, std::string>> corrections;  // (typed, corrected)
  int door_mentions = 0;
  Rejection rejection = Rejection::kNone;
  std::string reason;  // one sentence when rejected
};

// Never throws on any byte string; every problem is a Rejection with a reason.
Analysis analyze_instruction(std::string_view text, const Lexicon& lexicon, const TextLimits& limits = {});

// find_invalid_utf8 and edit_distance are slgp::text's (text.h).
using text::edit_distance;
using text::find_invalid_utf8;

// The text made safe to print and to store in JSON: control characters and
// bytes of invalid UTF-8 become \xNN, and anything past `max_bytes` is cut
// with a note of the full length.
std::string printable_text(std::string_view text, size_t max_bytes = 200);


// The dictionary word at edit distance 1 from an unknown word of at least 3
// characters, preferring the most plausible typing slip (swapped letters, a
// neighbouring key, a doubled or undoubled letter over other edits); nullopt
// for a known word, a short one, no candidate, or a tie.
std::optional<std::string> correct_spelling(std::string_view word, const Lexicon& lexicon);

// The keys next to a lower-case letter on a QWERTY keyboard ("" for others).
const char* keyboard_neighbours(char c);

}  // namespace slgp::language
