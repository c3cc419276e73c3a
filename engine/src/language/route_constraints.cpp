// The constraint grammar (route_constraints.h). An instruction's tokens are
// cut into clauses at clause marks and connectors; in each clause the door
// references (a colour, a place, "any", "the same", "different") take the
// negation whose scope they are in, the ordinal or wall name nearest them and
// the repetition word beside them; the positive references are then put on
// the walls in the order the route crosses them.
#include "slgp/engine/language/route_constraints.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

namespace slgp::language {
namespace {

enum class Role {
  kNone,
  kNegation,   // "avoid", "except", "other_than", ...
  kPlace,      // "left", "nearest", ... (kind in place_kind)
  kAny,        // "any", "whichever"
  kSame,       // "same", "identical"
  kDifferent,  // "different", "distinct"
  kTwice,      // "twice", "two_times"
  kEvery,      // "both_times", "always", "every_wall", ...
  kTwo,        // "two", "2": "two red doors"
  kOnce,       // "only once", "just once": a colour at exactly one wall
  kOr,         // "or", "nor"
  kSequence,   // "then", "after_that", "but", ...: a clause boundary in route order
  kAfter,      // "after", "before_that", "following": the clause after it comes first
  kVerb,       // "take", "go", "through", ...: ends a negation's scope once it has negated a door
};

struct Vocabulary {
  std::vector<std::string> words, negations;
  std::vector<std::pair<std::string, std::string>> phrases;
  std::unordered_map<std::string, Role> roles;
  std::unordered_map<std::string, DoorReference::Kind> places;
};

const Vocabulary& vocabulary() {
  static const Vocabulary v = [] {
    Vocabulary v;
    v.phrases = {{"other than", "other_than"},     {"apart from", "apart_from"},
                 {"anything but", "anything_but"}, {"everything but", "anything_but"},
                 {"any but", "anything_but"},       {"all but", "anything_but"},
                 {"anything except", "anything_but"}, {"everything except", "anything_but"},
                 {"all except", "anything_but"},    {"any except", "anything_but"},
                 {"instead of", "instead_of"},
                 {"rather than", "rather_than"},   {"stay away from", "stay_away_from"},
                 {"keep away from", "stay_away_from"}, {"steer clear of", "stay_away_from"},
                 {"keep clear of", "stay_away_from"}, {"stay clear of", "stay_away_from"},
                 {"stay off", "stay_away_from"},    {"keep off", "stay_away_from"},
                 {"keep out of", "stay_away_from"}, {"only once", "only_once"},
                 {"just once", "only_once"},        {"a single time", "only_once"},
                 {"do not", "dont"},
                 {"does not", "dont"},              {"must not", "dont"},
                 {"should not", "dont"},            {"but not", "but_not"},
                 {"two times", "twice"},            {"2 times", "twice"},
                 {"both times", "both_times"},      {"each time", "both_times"},
                 {"every time", "both_times"},      {"every wall", "both_times"},
                 {"each wall", "both_times"},       {"both walls", "both_times"},
                 {"all walls", "both_times"},       {"all the walls", "both_times"},
                 {"all the way", "both_times"},     {"at both", "both_times"},
                 {"next to", "next_to"},            {"close to", "next_to"},
                 {"left hand", "left"},             {"right hand", "right"},
                 {"left most", "leftmost"},         {"right most", "rightmost"},
                 {"one colour", "same"},            {"one color", "same"},
                 {"single colour", "same"},         {"single color", "same"}};
    const std::pair<const char*, Role> roles[] = {
        {"not", Role::kNegation},       {"no", Role::kNegation},         {"never", Role::kNegation},
        {"avoid", Role::kNegation},     {"avoiding", Role::kNegation},   {"avoids", Role::kNegation},
        {"without", Role::kNegation},   {"except", Role::kNegation},     {"excluding", Role::kNegation},
        {"exclude", Role::kNegation},   {"dont", Role::kNegation},       {"don", Role::kNegation},
        {"doesnt", Role::kNegation},    {"mustnt", Role::kNegation},     {"shouldnt", Role::kNegation},
        {"nor", Role::kNegation},       {"neither", Role::kNegation},    {"skip", Role::kNegation},
        {"skipping", Role::kNegation},  {"bypass", Role::kNegation},     {"bypassing", Role::kNegation},
        {"dodge", Role::kNegation},     {"dodging", Role::kNegation},    {"evade", Role::kNegation},
        {"evading", Role::kNegation},   {"ignore", Role::kNegation},     {"ignoring", Role::kNegation},
        {"other_than", Role::kNegation}, {"apart_from", Role::kNegation}, {"anything_but", Role::kNegation},
        {"instead_of", Role::kNegation}, {"rather_than", Role::kNegation}, {"stay_away_from", Role::kNegation},
        {"but_not", Role::kNegation},   {"besides", Role::kNegation},    {"forbidden", Role::kNegation},
        {"any", Role::kAny},            {"anything", Role::kAny},        {"whichever", Role::kAny},
        {"whatever", Role::kAny},       {"only", Role::kEvery},          {"same", Role::kSame},
        {"anywhere", Role::kAny},       {"every", Role::kAny},           {"all", Role::kAny},
        {"nothing", Role::kNegation},   {"only_once", Role::kOnce},
        {"isnt", Role::kNegation},      {"arent", Role::kNegation},      {"wont", Role::kNegation},
        {"cant", Role::kNegation},      {"cannot", Role::kNegation},
        {"identical", Role::kSame},     {"different", Role::kDifferent}, {"distinct", Role::kDifferent},
        {"twice", Role::kTwice},        {"both_times", Role::kEvery},    {"always", Role::kEvery},
        {"everywhere", Role::kEvery},   {"both", Role::kEvery},          {"two", Role::kTwo},
        {"2", Role::kTwo},              {"or", Role::kOr},               {"then", Role::kSequence},
        {"and_then", Role::kSequence},  {"after_that", Role::kSequence}, {"followed_by", Role::kSequence},
        {"next", Role::kSequence},      {"afterwards", Role::kSequence}, {"afterward", Role::kSequence},
        {"later", Role::kSequence},     {"subsequently", Role::kSequence}, {"finally", Role::kSequence},
        {"lastly", Role::kSequence},    {"but", Role::kSequence},        {"while", Role::kSequence},
        {"however", Role::kSequence},   {"after", Role::kAfter},         {"before_that", Role::kAfter},
        {"following", Role::kAfter},    {"take", Role::kVerb},           {"taking", Role::kVerb},
        {"go", Role::kVerb},            {"going", Role::kVerb},          {"use", Role::kVerb},
        {"using", Role::kVerb},         {"pass", Role::kVerb},           {"passing", Role::kVerb},
        {"cross", Role::kVerb},         {"crossing", Role::kVerb},       {"head", Role::kVerb},
        {"heading", Role::kVerb},       {"through", Role::kVerb},        {"enter", Role::kVerb},
        {"choose", Role::kVerb},        {"pick", Role::kVerb},           {"prefer", Role::kVerb},
        {"instead", Role::kVerb},       {"via", Role::kVerb},            {"drive", Role::kVerb},
        {"walk", Role::kVerb},          {"move", Role::kVerb},           {"get", Role::kVerb}};
    for (const auto& [word, role] : roles) v.roles[word] = role;
    using Kind = DoorReference::Kind;
    const std::pair<const char*, Kind> places[] = {
        {"left", Kind::kLeft},         {"leftmost", Kind::kLeft},       {"right", Kind::kRight},
        {"rightmost", Kind::kRight},   {"middle", Kind::kMiddle},       {"center", Kind::kMiddle},
        {"centre", Kind::kMiddle},     {"central", Kind::kMiddle},      {"nearest", Kind::kNearest},
        {"closest", Kind::kNearest},   {"near", Kind::kNearest},        {"nearer", Kind::kNearest},
        {"closer", Kind::kNearest},    {"next_to", Kind::kNearest},     {"farthest", Kind::kFarthest},
        {"furthest", Kind::kFarthest}, {"far", Kind::kFarthest}};
    for (const auto& [word, kind] : places) {
      v.places[word] = kind;
      v.roles[word] = Role::kPlace;
    }
    // Every word of a phrase is a known word, or the spelling corrector
    // would change it before the phrase is joined ("each" into "reach").
    for (const auto& [phrase, token] : v.phrases) {
      size_t start = 0;
      while (start < phrase.size()) {
        const size_t end = std::min(phrase.find(' ', start), phrase.size());
        v.words.push_back(phrase.substr(start, end - start));
        start = end + 1;
      }
    }
    for (const auto& [word, role] : v.roles) {
      if (role == Role::kNegation) {
        v.negations.push_back(word);
      } else {
        v.words.push_back(word);
      }
    }
    for (const char* w : {"hand", "most", "me", "you", "us", "agent", "robot", "colour", "color", "colours", "colors",
                          "time", "times", "again", "one", "ones", "way", "doors", "walls", "wall", "also", "do",
                          "does", "must", "should", "please", "just", "either", "fine", "long", "as", "it", "route",
                          "path", "want", "like", "would", "need", "touch", "touching", "single", "keep", "stay",
                          "away", "clear", "steer", "other", "than", "apart", "rather", "whatever", "though",
                          "although", "sure", "make", "is", "are", "ok", "okay", "allowed", "mind", "matter"}) {
      v.words.emplace_back(w);
    }
    return v;
  }();
  return v;
}

Role role_of(const Token& t) {
  if (t.word_class == WordClass::kColor) return Role::kNone;
  const auto it = vocabulary().roles.find(t.text);
  return it == vocabulary().roles.end() ? Role::kNone : it->second;
}

// The wall a wall marker names on a map of `walls` walls, -1 for none, -2 for
// one the map does not have ("middle" of an even count).
int wall_of_marker(std::string_view token, int walls) {
  static const std::unordered_map<std::string, int> fixed = {
      {"first", 0},  {"firstly", 0},  {"1st", 0},       {"at_first", 0},   {"to_start", 0}, {"to_begin", 0},
      {"to_start_with", 0}, {"initially", 0},       {"lower", 0},      {"bottom", 0},   {"wall_a", 0},
      {"first_wall", 0}, {"second", 1}, {"secondly", 1}, {"2nd", 1},       {"wall_b", 1},   {"second_wall", 1},
      {"third", 2},  {"thirdly", 2},  {"3rd", 2},       {"wall_c", 2},     {"third_wall", 2}, {"fourth", 3},
      {"fourthly", 3}, {"4th", 3},    {"wall_d", 3},    {"fourth_wall", 3}};
  const std::string key(token);
  if (const auto it = fixed.find(key); it != fixed.end()) return it->second < walls ? it->second : -2;
  if (key == "last" || key == "upper" || key == "top" || key == "last_wall") return walls - 1;
  if (key == "middle_wall") return walls % 2 == 1 ? walls / 2 : -2;
  return -1;
}

struct Clause {
  int begin = 0, end = 0;  // tokens [begin, end)
  Role opener = Role::kNone;  // the connector before it (kSequence, kAfter) or kNone
  bool sequential = false;    // opened by a connector of route order ("then", not "but")
};

bool is_order_connector(const std::string& token) {
  return token != "but" && token != "while" && token != "however";
}

std::string join_typed(const std::vector<Token>& tokens, const std::vector<bool>& keep) {
  std::string text;
  for (size_t i = 0; i < tokens.size(); ++i) {
    if (!keep[i]) continue;
    if (!text.empty()) text += ' ';
    text += tokens[i].typed;
  }
  return text;
}

std::string colors_or(const maze::Maze& maze, const std::vector<int>& colors) {
  std::string text;
  for (size_t i = 0; i < colors.size(); ++i) {
    if (i > 0) text += i + 1 == colors.size() ? " or " : ", ";
    text += maze.palette()[static_cast<size_t>(colors[i])];
  }
  return text;
}

const char* place_name(DoorReference::Kind kind) {
  switch (kind) {
    case DoorReference::Kind::kLeft: return "the left door";
    case DoorReference::Kind::kRight: return "the right door";
    case DoorReference::Kind::kMiddle: return "the middle door";
    case DoorReference::Kind::kNearest: return "the door nearest the agent";
    case DoorReference::Kind::kFarthest: return "the door farthest from the agent";
    default: return "a door";
  }
}

}  // namespace

Lexicon constraint_lexicon(const Lexicon& lexicon) {
  const Vocabulary& v = vocabulary();
  return lexicon.with_vocabulary(v.words, v.negations, v.phrases);
}

namespace {

// One reading of an instruction's tokens, in steps (the order of the
// header's comment): roles, clauses, each clause's doors, then their route order.
class Reader {
 public:
  Reader(const Analysis& analysis, const Lexicon& lexicon, const maze::Maze& maze)
      : tokens_(analysis.tokens), lexicon_(lexicon), maze_(maze), n_(static_cast<int>(tokens_.size())),
        roles_(static_cast<size_t>(n_)), aligner_keep_(static_cast<size_t>(n_), true) {}

  ConstraintReading read() {
    assign_roles();
    if (!constrained()) return reading_;
    split_clauses();
    clause_doors_.resize(clauses_.size());
    for (size_t c = 0; c < clauses_.size(); ++c) {
      if (!read_clause(c)) return reading_;
    }
    order_doors();
    // Only constraint words and no door ("twice", "not"): not a constraint
    // to read, so the aligner refuses it as any instruction without a door.
    if (reading_.doors.empty()) reading_.constrained = false;
    return reading_;
  }

 private:
  Role role(int i) const { return roles_[static_cast<size_t>(i)]; }
  const Token& token(int i) const { return tokens_[static_cast<size_t>(i)]; }
  bool is_color(int i) const { return token(i).word_class == WordClass::kColor; }

  void assign_roles() {
    for (int i = 0; i < n_; ++i) roles_[static_cast<size_t>(i)] = role_of(token(i));
    // "but" after "any" excludes ("any door but the green one").
    for (int i = 1; i < n_; ++i) {
      if (token(i).text != "but") continue;
      for (int k = i - 1; k >= 0 && k >= i - 2; --k) {
        if (role(k) == Role::kAny) roles_[static_cast<size_t>(i)] = Role::kNegation;
        if (token(k).word_class != WordClass::kDoor) break;
      }
    }
    // "any", "every", "all" before a colour or a place are determiners ("any
    // red doors", "all the left doors"); "every" and "all" name doors only
    // before a door noun ("avoid all the doors").
    for (int i = 0; i < n_; ++i) {
      if (role(i) != Role::kAny) continue;
      int k = i + 1;
      while (k < n_ && (token(k).text == "the" || token(k).text == "of")) ++k;
      const bool before_door = k < n_ && (is_color(k) || role(k) == Role::kPlace);
      const bool before_noun = k < n_ && token(k).word_class == WordClass::kDoor;
      const std::string& w = token(i).text;
      if (before_door || ((w == "every" || w == "all") && !before_noun)) roles_[static_cast<size_t>(i)] = Role::kNone;
    }
    // "middle" names a wall when a wall noun follows it, a door otherwise.
    for (int i = 0; i + 1 < n_; ++i) {
      if (token(i).text == "middle" && (token(i + 1).text == "wall" || token(i + 1).text == "walls")) {
        roles_[static_cast<size_t>(i)] = Role::kNone;
      }
    }
  }

  // A word the aligner cannot follow; a colour list joined by "or" counts
  // too; connectors and verbs alone do not.
  bool constrained() {
    for (int i = 0; i < n_; ++i) {
      const Role r = role(i);
      if (r == Role::kNegation || r == Role::kPlace || r == Role::kAny || r == Role::kSame || r == Role::kDifferent ||
          r == Role::kTwice || r == Role::kEvery || r == Role::kTwo || r == Role::kOnce ||
          (r == Role::kOr && i > 0 && i + 1 < n_)) {
        reading_.constrained = true;
      }
    }
    return reading_.constrained;
  }

  // Cut after a clause mark and before a connector.
  void split_clauses() {
    Clause current;
    for (int i = 0; i < n_; ++i) {
      const Role r = role(i);
      const bool connector = r == Role::kSequence || r == Role::kAfter;
      const bool order = connector && is_order_connector(token(i).text);
      if (connector && i > current.begin) {
        current.end = i;
        clauses_.push_back(current);
        current = Clause{i, i, r, order};
      } else if (connector && i == current.begin) {
        current.opener = r;
        current.sequential = order;
      }
      if (token(i).pause_after) {
        current.end = i + 1;
        clauses_.push_back(current);
        current = Clause{i + 1, i + 1, Role::kNone};
      }
    }
    if (current.begin < n_) {
      current.end = n_;
      clauses_.push_back(current);
    }
  }

  // A negated list goes on past a clause mark ("do not take the green, the
  // blue or the red door", "avoid red, blue and green") when the next clause
  // opens with "or" / "nor", or is nothing but doors and no connector follows
  // it ("avoid red, blue then green" takes blue).
  bool list_continues(size_t c) const {
    const Clause& clause = clauses_[c];
    if (clause.begin >= n_) return false;
    const Role first = role(clause.begin);
    if (first == Role::kOr || first == Role::kNegation) return true;
    if (clause.opener != Role::kNone) return false;
    if (c + 1 < clauses_.size() && clauses_[c + 1].opener != Role::kNone) return false;
    for (int i = clause.begin; i < clause.end; ++i) {
      const std::string& w = token(i).text;
      if (w == "the" || w == "a" || w == "an") continue;  // "and" opens a new clause: ", and the blue door second"
      return is_color(i) || role(i) == Role::kPlace;
    }
    return false;
  }

  // The doors of clause c, with their negation, walls and repetition.
  // False (with the refusal in reading_) for a wall the map lacks.
  bool read_clause(size_t c) {
    const Clause& clause = clauses_[c];
    std::vector<DoorReference>& doors = clause_doors_[c];
    bool negating = negating_carry_ && list_continues(c);
    bool negated_one = false;
    int negation_start = -1;
    std::vector<std::pair<int, int>> markers;  // (token, wall), or a repetition (kTwiceMark, kEveryMark)
    for (int i = clause.begin; i < clause.end; ++i) {
      const Token& t = token(i);
      const Role r = role(i);
      if (r == Role::kNegation) {
        if (t.text == "anything_but" && !negating) {  // "anything but red": a door of its own, all but red
          DoorReference any;
          any.kind = DoorReference::Kind::kAny;
          any.token = i;
          doors.push_back(any);
        }
        negating = true;
        negated_one = false;
        negation_start = i;
        continue;
      }
      if (r == Role::kVerb && negating && negated_one) negating = false;
      // Wall markers by the grammar's own table: aligners from before wall
      // markers have lexicons that list none.
      if (const int wall = wall_of_marker(t.text, maze_.wall_count()); wall != -1 && r != Role::kPlace) {
        if (wall == -2) {
          reading_.rejection = Rejection::kNoSuchDoor;
          reading_.reason = fmt::format("'{}' names a wall that {} does not have (it has {} wall{})", t.typed,
                                        maze_.name(), maze_.wall_count(), maze_.wall_count() == 1 ? "" : "s");
          return false;
        }
        markers.emplace_back(i, wall);
        continue;
      }
      if (r == Role::kTwice || r == Role::kEvery || r == Role::kTwo || r == Role::kOnce) {
        // Repetition: the nearest door of the clause ("red twice", "two red doors", "always red", "red only once").
        markers.emplace_back(i, r == Role::kEvery ? kEveryMark : r == Role::kOnce ? kOnceMark : kTwiceMark);
        continue;
      }
      DoorReference d;
      d.token = i;
      d.forbidden = negating;
      if (!door_kind(i, d, doors)) continue;
      if (d.forbidden) {
        negated_one = true;
        // Out of the aligner's text: the negation up to this door, and its door noun.
        const int last = i + 1 < clause.end && token(i + 1).word_class == WordClass::kDoor ? i + 1 : i;
        for (int k = negation_start >= 0 ? negation_start : clause.begin; k <= last; ++k) {
          aligner_keep_[static_cast<size_t>(k)] = false;
        }
      }
      doors.push_back(d);
    }
    negating_carry_ = negating;
    forbid_again(c, negation_start, doors, markers);
    bind_exceptions(clause, doors);
    attach_markers(doors, markers);
    return true;
  }

  // An "or" between tokens `previous` and i with nothing but articles and
  // door nouns beside it ("red or blue", "the blue or the green door").
  bool or_before(int i, int previous) const {
    bool seen = false;
    for (int k = previous + 1; k < i; ++k) {
      if (role(k) == Role::kOr) {
        seen = true;
      } else if (token(k).text != "the" && token(k).text != "a" && token(k).word_class != WordClass::kDoor) {
        return false;
      }
    }
    return seen;
  }

  // "red at the first wall but not at the second": a negation followed by
  // walls and no door forbids, at those walls, the door named before it (in
  // its clause, else the clause before).
  void forbid_again(size_t c, int negation_start, std::vector<DoorReference>& doors,
                    std::vector<std::pair<int, int>>& markers) {
    if (negation_start < 0) return;
    for (const DoorReference& d : doors) {
      if (d.token > negation_start) return;
    }
    const DoorReference* source = nullptr;
    for (const DoorReference& d : doors) {
      if (!d.forbidden && d.token < negation_start) source = &d;
    }
    if (source == nullptr && c > 0 && !clause_doors_[c - 1].empty()) source = &clause_doors_[c - 1].back();
    if (source == nullptr) return;
    const DoorReference copy = *source;
    std::vector<std::pair<int, int>> kept;
    for (const auto& [at, wall] : markers) {
      if (at > negation_start && wall >= 0) {
        DoorReference again = copy;
        again.forbidden = true;
        again.wall = wall;
        again.times = 1;
        again.by_aligner = false;
        again.token = at;
        doors.push_back(again);
        for (int k = negation_start; k <= at; ++k) aligner_keep_[static_cast<size_t>(k)] = false;
      } else {
        kept.emplace_back(at, wall);
      }
    }
    markers = std::move(kept);
  }

  // The kind of the door at token i; false when it is no door, or when it
  // joins the previous colour as an alternative ("red or blue").
  bool door_kind(int i, DoorReference& d, std::vector<DoorReference>& doors) const {
    const Role r = role(i);
    if (is_color(i)) {
      d.kind = DoorReference::Kind::kColor;
      d.color = lexicon_.color_index(token(i).text);
      if (!d.forbidden && !doors.empty() && or_before(i, doors.back().token) &&
          doors.back().kind == DoorReference::Kind::kColor && !doors.back().forbidden) {
        doors.back().alternatives.push_back(d.color);
        return false;
      }
      d.alternatives = {d.color};
      return true;
    }
    if (r == Role::kPlace) {
      d.kind = vocabulary().places.at(token(i).text);
    } else if (r == Role::kAny) {
      d.kind = DoorReference::Kind::kAny;
    } else if (r == Role::kSame) {
      d.kind = DoorReference::Kind::kSame;
    } else if (r == Role::kDifferent) {
      d.kind = DoorReference::Kind::kDifferent;
    } else {
      return false;
    }
    return true;
  }

  // What a forbidden door is excepted from: "any door except red",
  // "anything but red" (the "any" before it in the clause), or, in a clause
  // that goes on in route order with no door of its own ("red, then not
  // green"), an implicit next door. allowed_routes forbids it at that door's
  // wall when the instruction names more than one door, at every wall otherwise.
  static void bind_exceptions(const Clause& clause, std::vector<DoorReference>& doors) {
    int any_token = -1;
    bool positive_here = false, forbidden_here = false;
    for (const DoorReference& d : doors) {
      if (!d.forbidden && d.kind == DoorReference::Kind::kAny && any_token < 0) any_token = d.token;
      positive_here = positive_here || (!d.forbidden && d.kind != DoorReference::Kind::kSame &&
                                        d.kind != DoorReference::Kind::kDifferent);
      forbidden_here = forbidden_here || d.forbidden;
    }
    if (any_token < 0 && !positive_here && forbidden_here && clause.sequential) {
      DoorReference next_door;
      next_door.kind = DoorReference::Kind::kAny;
      next_door.token = clause.begin;
      next_door.implicit = true;
      doors.insert(doors.begin(), next_door);
      any_token = clause.begin;
    }
    if (any_token < 0) return;
    for (DoorReference& d : doors) {
      if (d.forbidden && d.token > any_token) d.excepted = any_token;
    }
  }

  // Ordinals, wall names and repetition words go to the nearest door of the
  // clause (ties: the one after); one ordinal with only forbidden doors to
  // all of them ("avoid red and blue at the first wall"); an ordinal alone
  // in its clause ("first, the red door") to the next clause's first door.
  void attach_markers(std::vector<DoorReference>& doors, const std::vector<std::pair<int, int>>& markers) {
    const auto nearest = [&](int at) -> DoorReference* {
      DoorReference* best = nullptr;
      int distance = 1 << 30;
      for (DoorReference& d : doors) {
        const int dist = std::abs(d.token - at);
        if (dist < distance || (dist == distance && d.token > at)) {
          distance = dist;
          best = &d;
        }
      }
      return best;
    };
    int wall_markers = 0;
    for (const auto& [at, wall] : markers) wall_markers += wall >= 0;
    const bool all_forbidden =
        !doors.empty() && std::all_of(doors.begin(), doors.end(), [](const DoorReference& d) { return d.forbidden; });
    for (const auto& [at, wall] : markers) {
      if (doors.empty()) {
        if (wall >= 0) pending_wall_ = wall;
      } else if (wall == kOnceMark) {
        nearest(at)->exactly_once = true;
      } else if (wall == kTwiceMark || wall == kEveryMark) {
        nearest(at)->times = wall == kTwiceMark ? 2 : DoorReference::kEveryWall;
      } else if (wall_markers == 1 && all_forbidden) {
        for (DoorReference& d : doors) d.wall = wall;
      } else if (DoorReference* d = nearest(at); d->wall < 0) {
        d->wall = wall;
      }
    }
    if (!doors.empty() && pending_wall_ >= 0 && doors.front().wall < 0 && markers.empty()) {
      doors.front().wall = pending_wall_;
      pending_wall_ = -1;
    }
  }

  // Route order (a clause opened by "after" / "before that" / "following"
  // comes before the clause it follows), then what the aligner reads: the
  // positive doors when they are plain colours, one each, once each ("avoid
  // red, take blue then green").
  void order_doors() {
    std::vector<size_t> order;
    for (size_t c = 0; c < clauses_.size(); ++c) {
      if (clauses_[c].opener == Role::kAfter && !order.empty()) {
        order.insert(order.end() - 1, c);
      } else {
        order.push_back(c);
      }
    }
    for (const size_t c : order) {
      for (DoorReference& d : clause_doors_[c]) reading_.doors.push_back(d);
    }
    bool plain = true, any_positive_color = false;
    for (const DoorReference& d : reading_.doors) {
      if (d.forbidden) continue;
      if (d.kind != DoorReference::Kind::kColor || d.alternatives.size() != 1 || d.times != 1 || d.exactly_once) {
        plain = false;
      }
      if (d.kind == DoorReference::Kind::kColor) any_positive_color = true;
    }
    for (int i = 0; i < n_; ++i) {
      const Role r = role(i);
      if (r == Role::kNegation || r == Role::kTwice || r == Role::kEvery || r == Role::kTwo || r == Role::kOr ||
          r == Role::kOnce || token(i).text == "either") {
        aligner_keep_[static_cast<size_t>(i)] = false;
      }
    }
    if (plain && any_positive_color) {
      reading_.aligner_text = join_typed(tokens_, aligner_keep_);
      for (DoorReference& d : reading_.doors) d.by_aligner = !d.forbidden;
    }
  }

  static constexpr int kTwiceMark = -10, kEveryMark = -11, kOnceMark = -12;
  const std::vector<Token>& tokens_;
  const Lexicon& lexicon_;
  const maze::Maze& maze_;
  int n_;
  std::vector<Role> roles_;
  std::vector<bool> aligner_keep_;
  std::vector<Clause> clauses_;
  std::vector<std::vector<DoorReference>> clause_doors_;
  bool negating_carry_ = false;  // a negated list continued into the next clause
  int pending_wall_ = -1;        // an ordinal alone in its clause
  ConstraintReading reading_;
};

// The first wall at or after `from` no door has taken yet (`walls` when none).
int next_free(const std::vector<bool>& taken, int from, int walls) {
  for (int w = from; w < walls; ++w) {
    if (!taken[static_cast<size_t>(w)]) return w;
  }
  return walls;
}

// The set of routes a reading allows, in steps: the positive doors on their
// walls, the forbidden ones, then every route tested against both.
class SetBuilder {
 public:
  SetBuilder(const ConstraintReading& reading, const maze::Maze& maze,
             const std::optional<std::vector<int>>& aligner_routes, const ReadingContext& context)
      : reading_(reading), maze_(maze), walls_(maze.wall_count()), aligner_routes_(aligner_routes),
        context_(context), agent_x_(context.x.value_or(maze.start().x_center())) {}

  RouteSetResult build() {
    if (!place_positive() || !add_forbidden()) return result_;
    if (same_ && different_) {
      return refuse(Rejection::kContradiction,
                    "the instruction asks for the same colour at every wall and for different colours");
    }
    if (same_) result_.constraints.push_back("the same colour at every wall");
    if (different_) result_.constraints.push_back("a different colour at every wall");
    filter();
    return result_;
  }

 private:
  // A test of one wall's door: colour alternatives or a place.
  struct WallTest {
    int wall;
    std::vector<int> colors;  // empty: by slot
    int slot = -1;
    bool forbidden = false;
  };
  // An "any" door placed: its token and the walls [wall, until) an exception
  // from it covers (an implicit one, "blue, after that avoid green", up to
  // the next door named after it).
  struct AnyDoor {
    int token, wall, until;
  };

  RouteSetResult refuse(Rejection rejection, std::string reason) {
    result_.rejection = rejection;
    result_.reason = std::move(reason);
    result_.routes.clear();
    return result_;
  }

  std::string describe(const DoorReference& d) const {
    if (d.kind == DoorReference::Kind::kColor) return fmt::format("the {} door", colors_or(maze_, d.alternatives));
    return place_name(d.kind);
  }

  // The slot a place names at `wall`; -1 with `problem` set when it has none.
  int slot_of_place(DoorReference::Kind kind, int wall, std::string& problem) const {
    const auto& doors = maze_.walls()[static_cast<size_t>(wall)].doors;
    const int count = static_cast<int>(doors.size());
    switch (kind) {
      case DoorReference::Kind::kLeft: return 0;
      case DoorReference::Kind::kRight: return count - 1;
      case DoorReference::Kind::kMiddle:
        if (count % 2 == 0) {
          problem = fmt::format("wall {} has {} doors, so no middle one", maze::Maze::wall_name(wall), count);
          return -1;
        }
        return count / 2;
      case DoorReference::Kind::kNearest:
      case DoorReference::Kind::kFarthest: {
        int best = 0;
        for (int s = 1; s < count; ++s) {
          const float d = std::abs(doors[static_cast<size_t>(s)].x_center() - agent_x_);
          const float b = std::abs(doors[static_cast<size_t>(best)].x_center() - agent_x_);
          if (kind == DoorReference::Kind::kNearest ? d < b : d > b) best = s;
        }
        return best;
      }
      default: return -1;
    }
  }

  // The tests of door d at the walls `on`; false (refused) for a place a wall lacks.
  bool add_tests(const DoorReference& d, const std::vector<int>& on, bool forbidden) {
    for (const int w : on) {
      WallTest test{w, {}, -1, forbidden};
      if (d.kind == DoorReference::Kind::kColor) {
        test.colors = d.alternatives;
      } else {
        std::string problem;
        test.slot = slot_of_place(d.kind, w, problem);
        if (test.slot < 0) return refuse(Rejection::kNoSuchDoor, problem), false;
      }
      tests_.push_back(test);
    }
    return true;
  }

  // The walls of one positive door: its named wall, or the lowest free ones
  // in order (two for "twice", all for "both times"); empty when none is left.
  std::vector<int> walls_of(const DoorReference& d) {
    if (d.wall >= 0) return {d.wall};
    std::vector<int> on;
    if (d.times == DoorReference::kEveryWall) {
      for (int w = 0; w < walls_; ++w) on.push_back(w);
      std::fill(taken_.begin(), taken_.end(), true);
      return on;
    }
    while (static_cast<int>(on.size()) < d.times && next_ < walls_) {
      if (!taken_[static_cast<size_t>(next_)]) {
        on.push_back(next_);
        taken_[static_cast<size_t>(next_)] = true;
      }
      ++next_;
    }
    if (static_cast<int>(on.size()) < d.times) on.clear();
    return on;
  }

  // Positive doors on walls: named walls first, then the others in order on
  // the lowest walls left.
  bool place_positive() {
    taken_.assign(static_cast<size_t>(walls_), false);
    for (const DoorReference& d : reading_.doors) {
      if (d.forbidden || d.by_aligner) continue;
      if (d.kind == DoorReference::Kind::kSame) {
        same_ = true;
      } else if (d.kind == DoorReference::Kind::kDifferent) {
        different_ = true;
      } else if (d.kind == DoorReference::Kind::kColor && d.exactly_once && d.wall < 0) {
        exactly_once_.push_back(d.color);  // "use red only once": at one wall, whichever
        result_.constraints.push_back(
            fmt::format("the {} door at exactly one wall", maze_.palette()[static_cast<size_t>(d.color)]));
      } else {
        if (d.wall >= 0) taken_[static_cast<size_t>(d.wall)] = true;
        in_order_.push_back(&d);
      }
    }
    for (const DoorReference* d : in_order_) {
      // A door placed after an implicit "any" ends the stretch its exception covers.
      for (AnyDoor& a : any_doors_) {
        if (a.until > a.wall + 1 && d->wall < 0 && next_ > a.wall) {
          a.until = std::min(a.until, next_free(taken_, next_, walls_));
        }
      }
      if (d->wall >= 0 && d->times == 2) {
        return refuse(Rejection::kNoSuchDoor, fmt::format("{} is asked for at wall {} and more than once", describe(*d),
                                                          maze::Maze::wall_name(d->wall))),
               false;
      }
      const std::vector<int> on = walls_of(*d);
      // An implicit next door past the last wall ("white, and after that
      // avoid red" on one wall): none; its exception holds at every wall.
      if (on.empty() && d->implicit) continue;
      if (on.empty()) {
        return refuse(Rejection::kTooManyDoors,
                      fmt::format("more doors are asked for than {} has walls ({}): a route crosses one door at "
                                  "each wall",
                                  maze_.name(), walls_)),
               false;
      }
      if (d->kind == DoorReference::Kind::kAny) {
        any_doors_.push_back({d->token, on.front(), d->implicit ? walls_ : on.front() + 1});
        continue;
      }
      if (!add_tests(*d, on, false)) return false;
      for (const int w : on) {
        result_.constraints.push_back(fmt::format("wall {}: {}", maze::Maze::wall_name(w), describe(*d)));
      }
    }
    return true;
  }

  // The walls a forbidden door holds at: its named wall, the stretch of the
  // "any" door it is excepted from, the wall ahead for "nearest", or every wall.
  std::vector<int> forbidden_walls(const DoorReference& d) const {
    if (d.wall >= 0) return {d.wall};
    const auto excepted =
        std::find_if(any_doors_.begin(), any_doors_.end(), [&](const AnyDoor& a) { return a.token == d.excepted; });
    std::vector<int> on;
    if (excepted != any_doors_.end() && in_order_.size() > 1) {
      for (int w = excepted->wall; w < excepted->until; ++w) on.push_back(w);
    } else if (d.kind == DoorReference::Kind::kNearest || d.kind == DoorReference::Kind::kFarthest) {
      on = {std::clamp(context_.next_wall, 0, walls_ - 1)};
    } else {
      for (int w = 0; w < walls_; ++w) on.push_back(w);
    }
    return on;
  }

  bool add_forbidden() {
    for (const DoorReference& d : reading_.doors) {
      if (!d.forbidden) continue;
      if (d.kind == DoorReference::Kind::kSame) {
        different_ = true;
        different_forbidden_ = true;
      } else if (d.kind == DoorReference::Kind::kDifferent) {
        same_ = true;
        same_forbidden_ = true;
      } else if (d.kind == DoorReference::Kind::kAny) {
        return refuse(Rejection::kEmptySet, "the instruction forbids every door; a route crosses one door at each wall"),
               false;
      } else if (d.kind == DoorReference::Kind::kColor && d.times == 2 && d.wall < 0) {
        at_most_once_.push_back(d.color);
        result_.constraints.push_back(
            fmt::format("the {} door at most once", maze_.palette()[static_cast<size_t>(d.color)]));
      } else {
        const std::vector<int> on = forbidden_walls(d);
        if (!add_tests(d, on, true)) return false;
        result_.constraints.push_back(
            on.size() == 1 ? fmt::format("wall {}: not {}", maze::Maze::wall_name(on.front()), describe(d))
                           : fmt::format("not {} at {}", describe(d),
                                         static_cast<int>(on.size()) == walls_ ? std::string("any wall")
                                                                                : fmt::format("{} walls", on.size())));
      }
    }
    return true;
  }

  bool satisfies(int route, bool positive_only) const {
    const std::vector<int> slots = maze_.route_slots(route);
    const std::vector<int> colors = maze_.route_colors(route);
    for (const WallTest& t : tests_) {
      if (positive_only && t.forbidden) continue;
      const auto w = static_cast<size_t>(t.wall);
      const bool hit = t.colors.empty() ? slots[w] == t.slot
                                        : std::find(t.colors.begin(), t.colors.end(), colors[w]) != t.colors.end();
      if (hit == t.forbidden) return false;
    }
    // The positive part alone ("the doors asked for") keeps what was asked
    // for, "the same colour" included, and drops what was forbidden.
    if (!positive_only) {
      for (const int c : at_most_once_) {
        if (std::count(colors.begin(), colors.end(), c) >= 2) return false;
      }
    }
    for (const int c : exactly_once_) {
      if (std::count(colors.begin(), colors.end(), c) != 1) return false;
    }
    const bool same = same_ && !(positive_only && same_forbidden_);
    const bool different = different_ && !(positive_only && different_forbidden_);
    if (same && std::adjacent_find(colors.begin(), colors.end(), std::not_equal_to<>()) != colors.end()) return false;
    if (different) {
      std::vector<int> sorted = colors;
      std::sort(sorted.begin(), sorted.end());
      if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) return false;
    }
    return true;
  }

  // Every route tested; an empty set refused as a contradiction when the
  // doors asked for exist but are forbidden, as empty otherwise.
  void filter() {
    std::vector<int> routes;
    if (aligner_routes_) {
      routes = *aligner_routes_;
      std::sort(routes.begin(), routes.end());
    } else {
      for (int r = 0; r < maze_.route_count(); ++r) routes.push_back(r);
    }
    for (const int r : routes) {
      if (satisfies(r, false)) result_.routes.push_back(r);
    }
    if (!result_.routes.empty()) return;
    bool positive_exists = false;
    for (const int r : routes) positive_exists = positive_exists || satisfies(r, true);
    std::string listed;
    for (size_t i = 0; i < result_.constraints.size(); ++i) listed += (i ? "; " : "") + result_.constraints[i];
    const bool asked = aligner_routes_.has_value() || !in_order_.empty() || same_ || !exactly_once_.empty();
    if (asked && positive_exists) {
      refuse(Rejection::kContradiction,
             fmt::format("the doors asked for are also forbidden ({}); drop one of the two", listed));
    } else {
      refuse(Rejection::kEmptySet, fmt::format("no route of {} satisfies every constraint ({})", maze_.name(), listed));
    }
  }

  const ConstraintReading& reading_;
  const maze::Maze& maze_;
  int walls_;
  const std::optional<std::vector<int>>& aligner_routes_;
  const ReadingContext& context_;
  float agent_x_;
  RouteSetResult result_;
  std::vector<WallTest> tests_;
  std::vector<int> at_most_once_;  // colours forbidden twice ("don't take red twice")
  std::vector<int> exactly_once_;  // colours asked for once ("use red only once")
  bool same_ = false, different_ = false;
  bool same_forbidden_ = false, different_forbidden_ = false;  // from "not different", "never the same"
  std::vector<bool> taken_;
  int next_ = 0;
  std::vector<const DoorReference*> in_order_;
  std::vector<AnyDoor> any_doors_;
};

}  // namespace

ConstraintReading read_constraints(const Analysis& analysis, const Lexicon& lexicon, const maze::Maze& maze) {
  return Reader(analysis, lexicon, maze).read();
}

RouteSetResult allowed_routes(const ConstraintReading& reading, const maze::Maze& maze,
                              const std::optional<std::vector<int>>& aligner_routes, const ReadingContext& context) {
  return SetBuilder(reading, maze, aligner_routes, context).build();
}

ReadingContext reading_context_at(const maze::Maze& maze, float x, float y) {
  ReadingContext context;
  context.x = x;
  context.y = y;
  for (const maze::Wall& wall : maze.walls()) context.next_wall += y >= static_cast<float>(wall.row + 1);
  return context;
}

}  // namespace slgp::language
