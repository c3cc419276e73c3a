// Held-out constraint instructions and their evaluation (route_constraints.h):
// phrasings that appear nowhere else (not in the aligner's templates, the
// tests or the documentation's examples), each with the set of routes it means
// computed from the template's meaning on the map, not by the grammar.
#include <algorithm>
#include <functional>

#include <fmt/format.h>

#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/route_constraints.h"
#include "slgp/engine/rng.h"

namespace slgp::language {
namespace {

// A route's doors: colour and slot at each wall, bottom first.
struct Doors {
  std::vector<int> colors, slots;
};
using Test = std::function<bool(const Doors&)>;

// What one drawn instruction means: the routes `allowed` keeps; `positive`
// keeps those its positive part alone allows, to tell a contradiction from an
// empty set (empty: the instruction only forbids).
struct Meaning {
  std::string text;
  Test allowed, positive;
};

// Everything a template may draw: colours (of the map's palette) and a wall.
struct Draw {
  const maze::Maze& maze;
  Rng& rng;
  int color() { return static_cast<int>(rng.uniform_int(maze.palette().size())); }
  int other_color(int not_this) {
    if (maze.palette().size() < 2) return not_this;
    int c = not_this;
    while (c == not_this) c = color();
    return c;
  }
  int wall() { return static_cast<int>(rng.uniform_int(static_cast<uint64_t>(maze.wall_count()))); }
  std::string name(int c) const { return maze.palette()[static_cast<size_t>(c)]; }
  // A route of the map, as "the X door then the Y door ..." with its colours.
  std::pair<std::string, std::vector<int>> route() {
    const int r = static_cast<int>(rng.uniform_int(static_cast<uint64_t>(maze.route_count())));
    const std::vector<int> colors = maze.route_colors(r);
    std::string text;
    for (size_t w = 0; w < colors.size(); ++w) text += fmt::format("{}the {} door", w ? " and then " : "", name(colors[w]));
    return {text, colors};
  }
};

const char* const kOrdinals[] = {"first", "second", "third", "fourth"};

bool any_wall(const Doors& d, int color) { return std::find(d.colors.begin(), d.colors.end(), color) != d.colors.end(); }

using Maker = std::function<Meaning(Draw&)>;
struct ConstraintTemplate {
  std::string family;
  Maker make;
  bool two_walls_only = false;  // repetition: "twice" means both walls only when there are two
  int min_walls = 1;
};

std::vector<ConstraintTemplate> templates() {
  std::vector<ConstraintTemplate> t;
  t.push_back({"forbid", [](Draw& d) {
                 const int c = d.color();
                 return Meaning{fmt::format("steer clear of the {} door", d.name(c)),
                                [c](const Doors& r) { return !any_wall(r, c); }, nullptr};
               }});
  t.push_back({"forbid", [](Draw& d) {
                 const int c = d.color();
                 return Meaning{fmt::format("whatever you do, never cross a {} doorway", d.name(c)),
                                [c](const Doors& r) { return !any_wall(r, c); }, nullptr};
               }});
  t.push_back({"forbid", [](Draw& d) {
                 const int c = d.color();
                 return Meaning{fmt::format("choose any gate other than the {} ones", d.name(c)),
                                [c](const Doors& r) { return !any_wall(r, c); }, nullptr};
               }});
  t.push_back({"forbid", [](Draw& d) {
                 const int a = d.color(), b = d.other_color(a);
                 return Meaning{fmt::format("keep away from {} and {}", d.name(a), d.name(b)),
                                [a, b](const Doors& r) { return !any_wall(r, a) && !any_wall(r, b); }, nullptr};
               }});
  t.push_back({"forbid_at", [](Draw& d) {
                 const int c = d.color(), w = d.wall();
                 return Meaning{fmt::format("at the {} wall do not pick the {} opening", kOrdinals[w], d.name(c)),
                                [c, w](const Doors& r) { return r.colors[static_cast<size_t>(w)] != c; }, nullptr};
               }});
  t.push_back({"forbid_at", [](Draw& d) {
                 const int c = d.color();
                 return Meaning{fmt::format("anything except {} at first", d.name(c)),
                                [c](const Doors& r) { return r.colors[0] != c; }, nullptr};
               }});
  t.push_back({"mixed", [](Draw& d) {
                 const auto [text, colors] = d.route();
                 const int c = d.other_color(colors.front());
                 const std::vector<int> want = colors;
                 return Meaning{fmt::format("without touching the {} door, take {}", d.name(c), text),
                                [want, c](const Doors& r) { return r.colors == want && !any_wall(r, c); },
                                [want](const Doors& r) { return r.colors == want; }};
               }});
  t.push_back({"mixed", [](Draw& d) {
                 const int a = d.color(), b = d.other_color(a);
                 return Meaning{fmt::format("start through {}, and after that avoid {}", d.name(a), d.name(b)),
                                [a, b](const Doors& r) { return r.colors[0] == a && !any_wall(r, b); },
                                [a](const Doors& r) { return r.colors[0] == a; }};
               }});
  for (const char* text : {"use the {} door at both walls", "go {} two times"}) {
    t.push_back({"repeat", [text](Draw& d) {
                   const int c = d.color();
                   const Test every_wall = [c](const Doors& r) {
                     return std::all_of(r.colors.begin(), r.colors.end(), [c](int x) { return x == c; });
                   };
                   return Meaning{fmt::format(fmt::runtime(text), d.name(c)), every_wall, every_wall};
                 },
                 true});
  }
  t.push_back({"same", [](Draw&) {
                 const Test same = [](const Doors& r) {
                   return std::adjacent_find(r.colors.begin(), r.colors.end(), std::not_equal_to<>()) == r.colors.end();
                 };
                 return Meaning{"keep to one colour all the way", same, same};
               }});
  t.push_back({"different", [](Draw&) {
                 const Test different = [](const Doors& r) {
                   std::vector<int> sorted = r.colors;
                   std::sort(sorted.begin(), sorted.end());
                   return std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
                 };
                 return Meaning{"never pass the same colour twice", different, different};
               }});
  t.push_back({"place", [](Draw& d) {
                 const int w = d.wall();
                 const int last = static_cast<int>(d.maze.walls()[static_cast<size_t>(w)].doors.size()) - 1;
                 return Meaning{fmt::format("the rightmost gap of the {} wall", kOrdinals[w]),
                                [w, last](const Doors& r) { return r.slots[static_cast<size_t>(w)] == last; }, nullptr};
               }});
  t.push_back({"place", [](Draw&) {
                 return Meaning{"leftmost opening, then the leftmost opening again",
                                [](const Doors& r) { return r.slots[0] == 0 && r.slots[1] == 0; }, nullptr};
               },
               false, 2});
  t.push_back({"contradiction", [](Draw& d) {
                 const auto [text, colors] = d.route();
                 const int c = colors.back();
                 const std::vector<int> want = colors;
                 return Meaning{fmt::format("{}, though stay away from {}", text, d.name(c)),
                                [](const Doors&) { return false; },
                                [want](const Doors& r) { return r.colors == want; }};
               }});
  t.push_back({"empty", [](Draw& d) {
                 std::string all;
                 const auto& palette = d.maze.palette();
                 for (size_t k = 0; k < palette.size(); ++k) {
                   all += fmt::format("{}{}", k == 0 ? "" : (k + 1 == palette.size() ? " nor " : ", "), palette[k]);
                 }
                 return Meaning{fmt::format("neither {}", all), [](const Doors&) { return false; }, nullptr};
               }});
  return t;
}

}  // namespace

std::vector<ConstraintInstruction> constraint_instructions(const maze::Maze& maze, int per_template, uint64_t seed) {
  std::vector<ConstraintInstruction> out;
  std::vector<Doors> routes;
  for (int r = 0; r < maze.route_count(); ++r) routes.push_back({maze.route_colors(r), maze.route_slots(r)});
  const std::vector<ConstraintTemplate> all = templates();
  for (size_t t = 0; t < all.size(); ++t) {
    if ((all[t].two_walls_only && maze.wall_count() != 2) || maze.wall_count() < all[t].min_walls) continue;
    for (int k = 0; k < per_template; ++k) {
      Rng rng = Rng::stream(seed, t * 1000003u + static_cast<uint64_t>(k));
      Draw draw{maze, rng};
      const Meaning meaning = all[t].make(draw);
      ConstraintInstruction c;
      c.text = meaning.text;
      c.family = all[t].family;
      bool positive = false;
      for (int r = 0; r < maze.route_count(); ++r) {
        if (meaning.allowed(routes[static_cast<size_t>(r)])) c.routes.push_back(r);
        positive = positive || (meaning.positive && meaning.positive(routes[static_cast<size_t>(r)]));
      }
      if (c.routes.empty()) c.expected = positive ? Rejection::kContradiction : Rejection::kEmptySet;
      out.push_back(std::move(c));
    }
  }
  return out;
}

ConstraintMetrics evaluate_constraints(Aligner& aligner, const std::vector<ConstraintInstruction>& instructions) {
  ConstraintMetrics m;
  for (const ConstraintInstruction& c : instructions) {
    const Match match = aligner.match(c.text);
    auto& family = m.by_family[c.family];
    ++family.first;
    ++m.instructions;
    bool right = false;
    if (c.expected == Rejection::kNone) {
      ++m.sets;
      right = match.accepted && match.routes == c.routes;
      m.exact_sets += right;
    } else {
      ++m.refusals;
      right = !match.accepted && match.rejection == c.expected;
      m.correct_refusals += right;
    }
    family.second += right;
    if (!right && m.failures.size() < 20) {
      std::string got = match.accepted ? "routes" : std::string(rejection_code(match.rejection));
      if (match.accepted) {
        for (const int r : match.routes) got += fmt::format(" {}", r);
      }
      std::string want = c.expected == Rejection::kNone ? "routes" : std::string(rejection_code(c.expected));
      for (const int r : c.routes) want += fmt::format(" {}", r);
      m.failures.emplace_back(c.text, fmt::format("expected {}, got {}{}", want, got,
                                                  match.reason.empty() ? "" : " (" + match.reason + ")"));
    }
  }
  m.set_accuracy = m.sets > 0 ? static_cast<double>(m.exact_sets) / m.sets : 1.0;
  m.refusal_accuracy = m.refusals > 0 ? static_cast<double>(m.correct_refusals) / m.refusals : 1.0;
  return m;
}

nlohmann::ordered_json to_json(const ConstraintMetrics& m) {
  nlohmann::ordered_json families = nlohmann::ordered_json::object();
  for (const auto& [name, counts] : m.by_family) families[name] = {{"instructions", counts.first}, {"right", counts.second}};
  nlohmann::ordered_json failures = nlohmann::ordered_json::array();
  for (const auto& [text, what] : m.failures) failures.push_back({{"instruction", text}, {"result", what}});
  return {{"instructions", m.instructions},
          {"sets", m.sets},
          {"exact_sets", m.exact_sets},
          {"set_accuracy", m.set_accuracy},
          {"refusals", m.refusals},
          {"correct_refusals", m.correct_refusals},
          {"refusal_accuracy", m.refusal_accuracy},
          {"by_family", families},
          {"failures", failures}};
}

}  // namespace slgp::language
