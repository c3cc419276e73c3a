// Composition of the explorer's screen into a CellGrid (see screen.h): the
// layout, the panels and their text. Pure functions of the session's state.
#include "explorer/screen.h"

#include <algorithm>
#include <cmath>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "explorer/explorer_session.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/text.h"
#include "slgp/render/ascii_map.h"

namespace slgp::explorer {
namespace {

constexpr int kCemPanelHeight = 8;             // the six CEM lines and the border
constexpr int kMinInstructionPanelHeight = 5;  // instruction, match, one route and the border
constexpr int kMinRightColumnWidth = 40;       // narrower, the CEM lines lose their ends: maze cells shrink first
constexpr int kWideLayoutWidth = 124;          // from here on the log gets its own column
constexpr int kWideRightColumnWidth = 44;
constexpr int kMinLogColumnWidth = 30;         // the wide layout's log column
constexpr int kMinLogRows = 1;                 // the narrow layout's log under the maze
constexpr std::string_view kMazeLegend = " @ G S *plan o elite ~mean :sample +path ";
constexpr std::string_view kShortMazeLegend = " @ G S *plan o elite ~mean : + ";
constexpr std::string_view kCompactMazeLegend = " @ G S * o ~ : + ";

Ink ink_of(render::MapInk ink) {
  switch (ink) {
    case render::MapInk::kFloor: return Ink::kDefault;
    case render::MapInk::kWallAdjacent: return Ink::kWallAdjacent;
    case render::MapInk::kWall: return Ink::kWall;
    case render::MapInk::kGreenDoor: return Ink::kGreen;
    case render::MapInk::kBlueDoor: return Ink::kBlue;
    case render::MapInk::kRedDoor: return Ink::kRed;
    case render::MapInk::kYellowDoor: return Ink::kYellow;
    case render::MapInk::kOtherDoor: return Ink::kOtherDoor;
    case render::MapInk::kStartRegion: return Ink::kStartRegion;
    case render::MapInk::kGoalRegion: return Ink::kGoalRegion;
    case render::MapInk::kAgent: return Ink::kAgent;
    case render::MapInk::kGoal: return Ink::kGoal;
    case render::MapInk::kPath: return Ink::kPath;
  }
  return Ink::kDefault;
}

bool is_door_ink(Ink ink) {
  return ink == Ink::kGreen || ink == Ink::kBlue || ink == Ink::kRed || ink == Ink::kYellow || ink == Ink::kOtherDoor;
}

// The palette colour's name of the door a route (its door `slots`) takes in `wall`.
const std::string& door_color_name(const maze::Maze& maze, const std::vector<int>& slots, size_t wall) {
  const maze::Door& door = maze.walls()[wall].doors[static_cast<size_t>(slots[wall])];
  return maze.palette()[static_cast<size_t>(door.color)];
}

// One printable glyph at text[i]: invalid bytes, control characters and
// wide (CJK, emoji) characters, which would break the columns, show as '?'.
char32_t decode(std::string_view text, size_t& i) {
  char32_t code = 0;
  const size_t n = slgp::text::decode_utf8_at(text, i, code);
  if (n == 0) {
    ++i;
    return U'?';
  }
  i += n;
  if (code < 0x20 || code == 0x7F || (code >= 0x80 && code < 0xA0)) return U'?';
  if (code >= 0x1100 && !(code >= 0x2000 && code < 0x2E80)) return U'?';
  return code;
}

struct Box {
  int x = 0, y = 0, width = 0, height = 0;
};

// How much a maze cell's character matters when two maze rows share a screen
// row (higher wins): agent > goal > start > plan > path > compared paths >
// doors > walls > elites > elite mean > samples > start/goal region > wall-
// adjacent > free. Doors and walls rank above the samples, as the samples
// never cover them on a row of their own (the maze stays readable).
int merge_rank(const Cell& c) {
  switch (c.ink) {
    case Ink::kAgent: return 13;
    case Ink::kGoal: return 12;
    case Ink::kStartRegion: return c.glyph == U'S' ? 11 : 2;  // the start's mark, or the region's tint
    case Ink::kPlan: return 10;
    case Ink::kPath: return 9;
    case Ink::kCompared1: case Ink::kCompared2: case Ink::kCompared3: case Ink::kCompared4: return 8;
    case Ink::kGreen: case Ink::kBlue: case Ink::kRed: case Ink::kYellow: case Ink::kOtherDoor: return 7;
    case Ink::kWall: return 6;
    case Ink::kElite: return 5;
    case Ink::kEliteMean: return 4;
    case Ink::kSample: return 3;
    case Ink::kGoalRegion: return 2;
    case Ink::kWallAdjacent: return 1;
    default: return 0;
  }
}

// A maze grid of one row per maze row (row 0 at the top) with every
// `rows_per_line` rows merged into one, counted from the bottom (y = 0 and 1
// share the bottom line; an odd height leaves the top row alone on the top
// line). Each character is the highest-ranked of its rows (merge_rank), the
// lowest on a tie.
int merged_lines(int rows, int rows_per_line) { return (rows + rows_per_line - 1) / rows_per_line; }

// The bottom row (top-down index) of merged line `line` (0 at the top).
int lowest_row_of_line(int rows, int rows_per_line, int line) {
  return rows - 1 - (merged_lines(rows, rows_per_line) - 1 - line) * rows_per_line;
}

// The row (top-down index) whose character merged line `line` shows in column `col`.
int shown_row(const CellGrid& rows, int rows_per_line, int line, int col) {
  const int lowest = lowest_row_of_line(rows.height(), rows_per_line, line);
  int best = lowest;
  for (int row = lowest - 1; row > lowest - rows_per_line && row >= 0; --row) {
    if (merge_rank(rows.at(col, row)) > merge_rank(rows.at(col, best))) best = row;
  }
  return best;
}

CellGrid merge_rows(const CellGrid& rows, int rows_per_line) {
  CellGrid merged(rows.width(), merged_lines(rows.height(), rows_per_line));
  for (int line = 0; line < merged.height(); ++line) {
    for (int col = 0; col < rows.width(); ++col) merged.at(col, line) = rows.at(col, shown_row(rows, rows_per_line, line, col));
  }
  return merged;
}

int code_points(std::string_view text) {
  int n = 0;
  for (size_t i = 0; i < text.size(); ++n) decode(text, i);
  return n;
}

// The first of `titles` that fits a box of `width` columns (draw_box clips the last one).
std::string fitting_title(const std::vector<std::string>& titles, int width) {
  for (const std::string& t : titles) {
    if (code_points(t) + 2 <= width - 4) return t;
  }
  return titles.back();
}

void draw_box(CellGrid& grid, const Box& box, std::string_view title, bool unicode) {
  const char32_t h = unicode ? U'─' : U'-', v = unicode ? U'│' : U'|';
  const char32_t tl = unicode ? U'┌' : U'+', tr = unicode ? U'┐' : U'+', bl = unicode ? U'└' : U'+',
                 br = unicode ? U'┘' : U'+';
  const int right = box.x + box.width - 1, bottom = box.y + box.height - 1;
  for (int c = box.x + 1; c < right; ++c) {
    grid.put_glyph(c, box.y, h, Ink::kBorder);
    grid.put_glyph(c, bottom, h, Ink::kBorder);
  }
  for (int r = box.y + 1; r < bottom; ++r) {
    grid.put_glyph(box.x, r, v, Ink::kBorder);
    grid.put_glyph(right, r, v, Ink::kBorder);
  }
  grid.put_glyph(box.x, box.y, tl, Ink::kBorder);
  grid.put_glyph(right, box.y, tr, Ink::kBorder);
  grid.put_glyph(box.x, bottom, bl, Ink::kBorder);
  grid.put_glyph(right, bottom, br, Ink::kBorder);
  if (!title.empty()) grid.put(box.x + 2, box.y, fmt::format(" {} ", title), Ink::kTitle, box.width - 4);
}

// The match line: the route matched (or, for one door, the wall-A door), or why the text was rejected.
void draw_match_line(CellGrid& grid, int x, int row, int width, const ExplorerSession& s) {
  const auto& match = s.match();
  const maze::Maze& maze = s.maze();
  if (match && match->accepted) {
    const int route = match->routes.front();
    std::string text;
    if (match->constrained && match->routes.size() > 1 && match->chosen_route >= 0) {
      text = fmt::format("allowed: {} routes (+), following route {} ({})", match->routes.size(), match->chosen_route,
                         maze.route_colors_text(match->chosen_route, " then "));
    } else if (route < 0 || route >= maze.route_count()) {
      text = fmt::format("matched: route {}", route);
    } else if (match->one_door) {
      std::string later_walls;
      for (size_t w = 1; w < maze.walls().size(); ++w) {
        later_walls += (w > 1 ? " and " : "") + maze::Maze::wall_name(static_cast<int>(w));
      }
      text = fmt::format("matched: {} door at A, any door at {}",
                         door_color_name(maze, maze.route_slots(route), 0), later_walls);
    } else {
      text = fmt::format("matched: route {} ({})", route, maze.route_colors_text(route, " then "));
    }
    if (!s.following_instruction()) text += fmt::format(" - {} ignores it", s.method());
    grid.put(x, row, text, Ink::kGood, width);
  } else if (match) {
    grid.put(x, row, fmt::format("rejected ({}): {}", language::rejection_code(match->rejection), match->reason),
             Ink::kError, width);
  }
}

// How a route is listed: matched, a nearest candidate of a rejection, its probability (-1: none).
struct RouteRow {
  int route = 0;
  bool matched = false, candidate = false;
  bool in_set = false;    // the match is a set of routes (constraints)
  bool followed = false;  // of that set, the one the planner follows
  float probability = -1;
};

// Every route in id order when `rows` hold them all; otherwise the best
// rows − 1 (matched, then candidates, then by probability, then by id) and
// the number not shown.
std::vector<RouteRow> listed_routes(const ExplorerSession& s, int rows, int& hidden) {
  const auto& match = s.match();
  std::vector<int> nearest;
  if (match && !match->accepted && match->has_signature) {
    for (const auto& n : match->nearest(3)) nearest.push_back(n.route);
  }
  std::vector<RouteRow> all;
  for (int route = 0; route < s.maze().route_count(); ++route) {
    RouteRow r{.route = route};
    r.matched = match && match->accepted &&
                std::find(match->routes.begin(), match->routes.end(), route) != match->routes.end();
    r.candidate = std::find(nearest.begin(), nearest.end(), route) != nearest.end();
    r.in_set = match && match->accepted && match->constrained && match->routes.size() > 1;
    r.followed = r.matched && r.in_set && match->chosen_route == route;
    if (match && match->has_signature && static_cast<size_t>(route) < match->scores.size()) {
      r.probability = match->scores[static_cast<size_t>(route)].probability;
    }
    all.push_back(r);
  }
  hidden = 0;
  if (static_cast<int>(all.size()) <= rows) return all;
  std::stable_sort(all.begin(), all.end(), [](const RouteRow& a, const RouteRow& b) {
    if (a.followed != b.followed) return a.followed;
    if (a.matched != b.matched) return a.matched;
    if (a.candidate != b.candidate) return a.candidate;
    return a.probability > b.probability;
  });
  const int shown = std::max(0, rows - 1);
  hidden = static_cast<int>(all.size()) - shown;
  all.resize(static_cast<size_t>(shown));
  return all;
}

// One route: its marker, id, door initials (bottom wall first, in their
// colours), a bar of its probability and the number.
void draw_route_row(CellGrid& grid, int x, int row, int width, const maze::Maze& maze, const RouteRow& r,
                    bool unicode) {
  const int id_width = static_cast<int>(std::to_string(std::max(0, maze.route_count() - 1)).size());
  const int walls = static_cast<int>(maze.walls().size());
  const int bar_width = std::max(4, width - 14 - (walls - 2) - (id_width - 1));
  int c = x;
  // ">" the route followed (or matched), "+" another route a set of routes allows, "?" a nearest candidate.
  const bool allowed_only = r.matched && r.in_set && !r.followed;
  c += grid.put(c, row, allowed_only ? "+" : r.matched ? ">" : r.candidate ? "?" : " ",
                r.matched ? Ink::kGood : Ink::kError);
  c += grid.put(c, row, fmt::format("{:>{}} ", r.route, id_width), Ink::kDefault);
  const std::vector<int> slots = maze.route_slots(r.route);
  for (size_t w = 0; w < slots.size(); ++w) {
    const std::string& color = door_color_name(maze, slots, w);
    grid.put_glyph(c++, row, static_cast<char32_t>(render::door_glyph(color)), ink_of(render::door_ink(color)));
  }
  ++c;
  const int filled = r.probability < 0 ? 0 : static_cast<int>(std::lround(r.probability * bar_width));
  for (int k = 0; k < bar_width; ++k) {
    if (k < filled) grid.put_glyph(c + k, row, unicode ? U'█' : U'#', r.matched ? Ink::kGood : Ink::kBar);
    else grid.put_glyph(c + k, row, unicode ? U'░' : U'.', Ink::kDim);
  }
  c += bar_width + 1;
  grid.put(c, row, r.probability < 0 ? "   -" : fmt::format("{:4.2f}", r.probability), Ink::kDefault);
}

void draw_instruction_panel(CellGrid& grid, const Box& box, const ExplorerSession& s, bool unicode) {
  draw_box(grid, box, "instruction", unicode);
  const int x = box.x + 2, width = box.width - 4;
  int row = box.y + 1;
  if (s.instruction().empty()) {
    grid.put(x, row, "(none) type one, e.g. red door then green door", Ink::kDim, width);
  } else {
    grid.put(x, row, fmt::format("\"{}\"", s.instruction()), Ink::kDefault, width);
  }
  draw_match_line(grid, x, ++row, width, s);
  ++row;
  // The match over the routes: one bar of probability per route.
  const int bottom = box.y + box.height - 1;
  int hidden = 0;
  for (const RouteRow& r : listed_routes(s, bottom - row, hidden)) {
    draw_route_row(grid, x, row++, width, s.maze(), r, unicode);
  }
  if (hidden > 0) {
    grid.put(x, row, fmt::format("  {} more route{} not shown", hidden, hidden == 1 ? "" : "s"), Ink::kDim, width);
  }
}

// Greedy word wrap to `width` code points: a line breaks after its last
// space that fits; a word longer than the width is cut.
std::vector<std::string> wrap_words(std::string_view text, int width) {
  std::vector<std::string> lines;
  std::vector<std::string_view> points;  // code points of the current line
  int last_space = -1;                   // index in `points` of the line's last space
  auto flush = [&](size_t count) {
    std::string line;
    for (size_t k = 0; k < count; ++k) line.append(points[k]);
    lines.push_back(std::move(line));
    points.erase(points.begin(), points.begin() + static_cast<std::ptrdiff_t>(count));
    last_space = -1;
    for (size_t k = 0; k < points.size(); ++k) if (points[k] == " ") last_space = static_cast<int>(k);
  };
  size_t i = 0;
  while (i < text.size()) {
    const size_t begin = i;
    decode(text, i);
    points.push_back(text.substr(begin, i - begin));
    if (points.back() == " ") last_space = static_cast<int>(points.size()) - 1;
    if (static_cast<int>(points.size()) > width) {
      if (last_space > 0) {
        flush(static_cast<size_t>(last_space));
        points.erase(points.begin());  // the space at the break
        last_space = -1;
        for (size_t k = 0; k < points.size(); ++k) if (points[k] == " ") last_space = static_cast<int>(k);
      } else {
        flush(static_cast<size_t>(width));
      }
    }
  }
  if (!points.empty() || lines.empty()) flush(points.size());
  return lines;
}

void draw_log(CellGrid& grid, const Box& box, const ExplorerSession& s, bool boxed, bool unicode, int scroll) {
  int top = box.y, left = box.x, width = box.width, bottom = box.y + box.height;  // content rows [top, bottom)
  if (boxed) {
    draw_box(grid, box, "log", unicode);
    top += 1, left += 1, width -= 2, bottom -= 1;
  } else if (box.height > 1) {  // one row shows the newest line, the panels above closing it off
    for (int c = box.x; c < box.x + box.width; ++c) grid.put_glyph(c, box.y, unicode ? U'─' : U'-', Ink::kBorder);
    grid.put(box.x + 2, box.y, " log ", Ink::kTitle);
    top += 1;
  }
  if (width <= 0 || bottom <= top) return;
  // Wrap the newest lines upwards from the bottom (scrolled: from `scroll` lines back, and say so).
  int row = bottom - 1;
  const auto& log = s.log();
  const int skipped = std::clamp(scroll, 0, std::max(0, static_cast<int>(log.size()) - 1));
  if (skipped > 0 && row >= top) {
    grid.put(left, row--, fmt::format("-- {} newer line{} below (PageDown, wheel) --", skipped, skipped == 1 ? "" : "s"),
             Ink::kTitle, width);
  }
  for (auto it = log.rbegin() + skipped; it != log.rend() && row >= top; ++it) {
    const Ink ink = it->kind == LogKind::kError     ? Ink::kError
                    : it->kind == LogKind::kCommand ? Ink::kCommand
                    : it->kind == LogKind::kInfo    ? Ink::kDim
                                                    : Ink::kDefault;
    const std::vector<std::string> chunks = wrap_words(it->text, width);
    for (auto chunk = chunks.rbegin(); chunk != chunks.rend() && row >= top; ++chunk, --row) {
      grid.put(left, row, *chunk, ink, width);
    }
  }
}

void draw_too_small(CellGrid& grid, const ScreenOptions& o) {
  const std::string lines[] = {
      fmt::format("terminal {}x{} is too small", o.width, o.height),
      fmt::format("the explorer needs {}x{}:", kMinScreenWidth, kMinScreenHeight),
      "please resize it (F10 quits)",
  };
  const int top = std::max(0, o.height / 2 - 1);
  for (int k = 0; k < 3; ++k) {
    const int length = static_cast<int>(lines[k].size());
    grid.put(std::max(0, (o.width - length) / 2), top + k, lines[k], k == 0 ? Ink::kError : Ink::kDefault);
  }
}

}  // namespace


int CellGrid::put(int column, int row, std::string_view text, Ink ink, int max_columns) {
  int written = 0;
  size_t i = 0;
  while (i < text.size() && written < max_columns) {
    const char32_t glyph = decode(text, i);
    put_glyph(column + written, row, glyph, ink);
    ++written;
  }
  return written;
}

void CellGrid::put_glyph(int column, int row, char32_t glyph, Ink ink) {
  if (contains(column, row)) at(column, row) = {glyph, ink};
}

std::string CellGrid::row_text(int row) const {
  std::string out;
  for (int c = 0; c < width_; ++c) out += slgp::text::encode_utf8(at(c, row).glyph);
  return out;
}

std::string CellGrid::text() const {
  std::string out;
  for (int r = 0; r < height_; ++r) {
    std::string line = row_text(r);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    out += line + "\n";
  }
  return out;
}

std::string sparkline(const std::vector<double>& values, int width, bool unicode) {
  static const char32_t kUnicodeLevels[] = {U'▁', U'▂', U'▃', U'▄', U'▅', U'▆', U'▇', U'█'};
  static const char kAsciiLevels[] = {'_', '.', '-', ':', '=', '+', '*', '#'};
  std::string out;
  const size_t count = std::min(values.size(), static_cast<size_t>(std::max(0, width)));
  for (size_t k = values.size() - count; k < values.size(); ++k) {
    const double v = std::clamp(values[k], 0.0, 1.0);
    const int level = std::min(7, static_cast<int>(v * 8));
    out += unicode ? slgp::text::encode_utf8(kUnicodeLevels[level]) : std::string(1, kAsciiLevels[level]);
  }
  return out;
}

std::string scaled_sparkline(const std::vector<double>& values, int width, bool unicode) {
  const size_t count = std::min(values.size(), static_cast<size_t>(std::max(0, width)));
  if (count == 0) return "";
  const auto first = values.end() - static_cast<std::ptrdiff_t>(count);
  const auto [lo, hi] = std::minmax_element(first, values.end());
  std::vector<double> scaled;
  for (auto it = first; it != values.end(); ++it) scaled.push_back(*hi > *lo ? (*it - *lo) / (*hi - *lo) : 0.5);
  return sparkline(scaled, width, unicode);
}

CellGrid maze_cells(const ExplorerSession& s, bool unicode, int cell_width, int rows_per_line) {
  (void)unicode;
  const maze::Maze& maze = s.maze();
  const render::MapGrid map = render::maze_grid(maze, cell_width, true);
  CellGrid grid(map.width(), map.height());
  for (int row = 0; row < map.height(); ++row) {
    for (int col = 0; col < map.width(); ++col) {
      const render::MapCell& m = map.at(col, row);
      // The region labels ('S', '*') would read as markers: keep only the tint.
      const bool label = m.ink == render::MapInk::kStartRegion || m.ink == render::MapInk::kGoalRegion;
      grid.at(col, row) = {static_cast<char32_t>(label ? ' ' : m.glyph), ink_of(m.ink)};
    }
  }
  auto cell_of = [&](float x, float y, int& col, int& row) {
    if (!(x >= 0 && y >= 0 && x < static_cast<float>(maze.width()) && y < static_cast<float>(maze.height()))) {
      return false;
    }
    col = std::min(grid.width() - 1, static_cast<int>(x * static_cast<float>(cell_width)));
    row = maze.height() - 1 - static_cast<int>(y);
    return true;
  };
  // Samples and elites do not cover walls and doors, so the maze stays readable.
  auto mark_free = [&](float x, float y, char32_t glyph, Ink ink) {
    int col = 0, row = 0;
    if (!cell_of(x, y, col, row)) return;
    const Ink under = grid.at(col, row).ink;
    if (under == Ink::kWall || is_door_ink(under)) return;
    grid.at(col, row) = {glyph, ink};
  };
  auto mark = [&](float x, float y, char32_t glyph, Ink ink) {
    int col = 0, row = 0;
    if (cell_of(x, y, col, row)) grid.at(col, row) = {glyph, ink};
  };
  if (const planner::IterationReport* r = s.last_report()) {
    std::vector<bool> elite(static_cast<size_t>(std::max(0, r->samples)), false);
    for (int i : r->elite_indices) {
      if (i >= 0 && i < r->samples) elite[static_cast<size_t>(i)] = true;
    }
    const Eigen::Index steps = r->rollouts.rows() / 4;
    for (int pass = 0; pass < 2; ++pass) {  // samples first, elites over them
      for (Eigen::Index i = 0; i < std::min<Eigen::Index>(r->samples, r->rollouts.cols()); ++i) {
        if (elite[static_cast<size_t>(i)] != (pass == 1)) continue;
        for (Eigen::Index t = 1; t < steps; ++t) {
          mark_free(r->rollouts(4 * t, i), r->rollouts(4 * t + 1, i), pass ? U'o' : U':',
                    pass ? Ink::kElite : Ink::kSample);
        }
      }
    }
  }
  if (const planner::IterationReport* r = s.last_report()) {
    const std::vector<render::Point> mean = elite_mean_path(*r);
    for (size_t t = 1; t < mean.size(); ++t) mark_free(mean[t].x, mean[t].y, U'~', Ink::kEliteMean);
  }
  if (const planner::Plan* best = s.best_plan()) {
    for (Eigen::Index t = 1; t < best->states.cols(); ++t) mark(best->states(0, t), best->states(1, t), U'*', Ink::kPlan);
  }
  if (const auto& c = s.comparison()) {
    constexpr Ink kInks[] = {Ink::kCompared1, Ink::kCompared2, Ink::kCompared3, Ink::kCompared4};
    for (size_t k = 0; k < c->runs.size(); ++k) {
      for (const auto& p : c->runs[k].result.path) {
        mark_free(p.x, p.y, static_cast<char32_t>(U'1' + k), kInks[k % std::size(kInks)]);
      }
    }
  }
  for (const auto& p : s.executed_path()) mark(p.x, p.y, U'+', Ink::kPath);
  mark(s.start().x, s.start().y, U'S', Ink::kStartRegion);
  mark(s.goal_x(), s.goal_y(), U'G', Ink::kGoal);
  mark(s.state().x, s.state().y, U'@', Ink::kAgent);
  return rows_per_line > 1 ? merge_rows(grid, rows_per_line) : grid;
}

std::vector<std::string> cem_lines(const ExplorerSession& s, int width, bool unicode) {
  const planner::ParamTable& table = s.params();
  auto param = [&](const char* name) { return table.find(name) ? table.get(name) : std::string("-"); };
  std::vector<std::string> lines;
  const planner::IterationReport* r = s.last_report();
  lines.push_back(fmt::format("method {}  iter {}/{}  mode {}", s.method(), r ? r->iteration : 0,
                              s.planner().iterations_per_plan(), param("elite_mode")));
  lines.push_back(fmt::format("{} {}  {} {}{}  N {}  K {}  H {}", unicode ? "α" : "alpha", param("alpha"),
                              unicode ? "τ" : "tau", param("tau"),
                              s.calibrated() || !s.learned_models() ? "" : " UNCALIBRATED",
                              param("samples"), param("elites"), param("horizon")));
  if (r) {
    lines.push_back(fmt::format("safe mass {} {:.3f}  feasible {}/{}", sparkline(s.safe_mass_history(), 12, unicode),
                                r->safe_mass, r->feasible, r->samples));
    lines.push_back(fmt::format("cost {} best {:.2f}  elite {:.2f}  fallback {}",
                                scaled_sparkline(s.cost_history(), 8, unicode), r->best_cost, r->elite_mean_cost,
                                r->fell_back ? "YES" : "no"));
    lines.push_back(fmt::format("{:.2f} ms/iter  step {}  {:.2f} to goal", r->milliseconds, s.steps_executed(),
                                maze::Maze::goal_distance(s.state(), s.goal_x(), s.goal_y())));
  } else {
    lines.push_back("safe mass -  feasible -");
    lines.push_back("no iteration yet: `step` (F2) runs one");
    lines.push_back(fmt::format("step {}  {:.2f} to goal", s.steps_executed(),
                                maze::Maze::goal_distance(s.state(), s.goal_x(), s.goal_y())));
  }
  // Without an instruction, slgp follows the doors of the shortest route (known after its first iteration).
  const std::string doors = r ? s.followed_doors() : "";
  const std::string no_instruction =
      doors.empty() ? "steering to the goal (no instruction)" : "shortest route: " + doors;
  const auto [written, frames] = s.export_progress();
  std::string status = frames > 0              ? fmt::format("EXPORTING frame {}/{} - any key stops", written, frames)
                       : s.comparing()         ? fmt::format("COMPARING ({}/{} episodes done) - any key stops",
                                                             s.compare_progress().first, s.compare_progress().second)
                       : s.playing()           ? "PLAYING - any key stops"
                       : s.reached_goal()      ? "goal reached - `reset` starts again"
                       : s.following_instruction() ? "following the instruction"
                                                   : no_instruction;
  lines.push_back(status);
  if (width > 0) {
    for (auto& l : lines) {
      // Clip by code points (the α/τ/sparkline glyphs are multi-byte).
      size_t i = 0;
      int columns = 0;
      while (i < l.size() && columns < width) decode(l, i), ++columns;
      l.resize(i);
    }
  }
  return lines;
}

std::vector<std::string> step_lines(const ExplorerSession& s, int rows) {
  const std::vector<StepRecord>& steps = s.step_records();
  int unsafe = 0, collisions = 0, fallbacks = 0;
  float lowest = 1;
  for (const StepRecord& r : steps) {
    unsafe += r.safe ? 0 : 1;
    collisions += r.collision ? 1 : 0;
    fallbacks += r.fell_back ? 1 : 0;
    lowest = std::min(lowest, r.plan_safety);
  }
  std::vector<std::string> lines;
  if (steps.empty()) {
    lines.push_back("no step executed in this episode: `exec` (F3) or `play` (F4) runs some");
  } else {
    lines.push_back(fmt::format("{} step{}: {} unsafe ({:.1f}%), {} collision{}, {} fallback{}, lowest plan min c {:.3f}",
                                steps.size(), steps.size() == 1 ? "" : "s", unsafe,
                                100.0 * unsafe / static_cast<double>(steps.size()), collisions,
                                collisions == 1 ? "" : "s", fallbacks, fallbacks == 1 ? "" : "s", lowest));
  }
  const auto& episodes = s.episodes();
  if (!episodes.empty()) {
    int reached = 0, as_instructed = 0, instructed = 0;
    for (const EpisodeRecord& e : episodes) {
      reached += e.success ? 1 : 0;
      if (e.instructed_route >= 0) ++instructed, as_instructed += e.route == e.instructed_route ? 1 : 0;
    }
    std::string line = fmt::format("finished episodes {}: goal reached in {}", episodes.size(), reached);
    if (instructed > 0) line += fmt::format(", instructed route taken in {}/{}", as_instructed, instructed);
    lines.push_back(line);
  }
  if (steps.empty()) return lines;
  lines.push_back(" step      x      y     ax     ay  safe mass  plan min c  label");
  const size_t first = rows < 0 || steps.size() <= static_cast<size_t>(rows) ? 0 : steps.size() - static_cast<size_t>(rows);
  for (size_t k = first; k < steps.size(); ++k) {
    const StepRecord& r = steps[k];
    std::string label = r.collision ? "COLLISION" : r.safe ? "safe" : "UNSAFE";
    if (r.fell_back) label += " fallback";
    lines.push_back(fmt::format("{:5d} {:6.2f} {:6.2f} {:6.2f} {:6.2f} {:10.3f} {:11.3f}  {}", r.step, r.state.x,
                                r.state.y, r.action.ax, r.action.ay, r.safe_mass, r.plan_safety, label));
  }
  return lines;
}

void draw_steps(CellGrid& grid, const Box& box, const ExplorerSession& s, bool unicode) {
  if (box.height < 3 || box.width < 10) return;
  draw_box(grid, box, "steps", unicode);
  const int rows = box.height - 2;
  // The summary lines (one, a second once an episode finished) and the column
  // header stay; the latest steps fill the rest.
  const int fixed = 1 + (s.episodes().empty() ? 0 : 1) + (s.step_records().empty() ? 0 : 1);
  const std::vector<std::string> lines = step_lines(s, std::max(0, rows - fixed));
  for (int k = 0; k < rows && k < static_cast<int>(lines.size()); ++k) {
    const std::string& l = lines[static_cast<size_t>(k)];
    const bool header = k < fixed;
    const bool bad = !header && (l.find("UNSAFE") != std::string::npos || l.find("COLLISION") != std::string::npos);
    grid.put(box.x + 2, box.y + 1 + k, l, header ? Ink::kTitle : bad ? Ink::kError : Ink::kDefault, box.width - 4);
  }
}

namespace {

// Where the panels go: the maze panel top left (two characters per cell,
// one when two would squeeze the right column; clipped when even one does
// not fit; two maze rows a screen row when the rows are too few), the
// instruction and CEM panels beside it, and below them the log (or, wide,
// the executed steps, the log taking a column of its own). A merged maze
// leaves rows: the right column runs down to the command line and the log
// fills the maze's column under it (in the wide layout the steps panel keeps
// the width of both, under the taller of the two).
struct ScreenLayout {
  bool wide = false;
  int cell_width = 2;     // characters per maze cell
  int rows_per_line = 1;  // maze rows per screen row: 2 (or more) when the maze is taller than the rows there are
  Box maze, instruction, cem, below, log;
};

ScreenLayout screen_layout(const maze::Maze& maze, const ScreenOptions& o) {
  ScreenLayout l;
  l.wide = o.width >= kWideLayoutWidth;
  const int right_min = l.wide ? kWideRightColumnWidth + kMinLogColumnWidth : kMinRightColumnWidth;
  l.cell_width = maze.width() * 2 + 2 + right_min <= o.width ? 2 : 1;
  const int input_row = o.height - 2;
  const int maze_rows = std::max(1, input_row - (l.wide ? 0 : kMinLogRows) - 2);  // inside the box's border
  l.rows_per_line = (maze.height() + maze_rows - 1) / maze_rows;
  const int lines = (maze.height() + l.rows_per_line - 1) / l.rows_per_line;
  l.maze = {0, 0, std::min(maze.width() * l.cell_width + 2, o.width - right_min), lines + 2};
  // A merged maze is shorter than the rows there are: the right column runs down to the command line and
  // the log takes the rows under the maze (wide, the steps keep their width under both).
  const bool merged = l.rows_per_line > 1 && !l.wide;
  const int top_height = merged ? input_row : std::max(l.maze.height, kMinInstructionPanelHeight + kCemPanelHeight);
  const int right_x = l.maze.width;
  const int right_width = l.wide ? kWideRightColumnWidth : o.width - right_x;
  l.instruction = {right_x, 0, right_width, top_height - kCemPanelHeight};
  l.cem = {right_x, l.instruction.height, right_width, kCemPanelHeight};
  if (merged) {
    l.below = {0, l.maze.height, right_x, input_row - l.maze.height};
  } else {
    l.below = {0, top_height, l.wide ? right_x + right_width : o.width, input_row - top_height};
  }
  l.log = {right_x + right_width, 0, o.width - right_x - right_width, input_row};
  return l;
}

// The maze panel: the maze's cells clipped to the box, and the legend of
// the marks on its bottom border (without the words when they do not fit).
void draw_maze_panel(CellGrid& grid, const ScreenLayout& layout, const ExplorerSession& s, bool unicode) {
  const Box& box = layout.maze;
  const std::string& name = s.maze().name();
  std::vector<std::string> titles = {"maze: " + name, name, "maze"};
  if (layout.rows_per_line > 1) titles.insert(titles.begin(), fmt::format("maze: {}, {} rows a line", name, layout.rows_per_line));
  draw_box(grid, box, fitting_title(titles, box.width), unicode);
  const CellGrid maze = maze_cells(s, unicode, layout.cell_width, layout.rows_per_line);
  for (int row = 0; row < std::min(maze.height(), box.height - 2); ++row) {
    for (int col = 0; col < std::min(maze.width(), box.width - 2); ++col) grid.at(1 + col, 1 + row) = maze.at(col, row);
  }
  const int room = box.width - 4;
  const std::string_view legend = static_cast<int>(kMazeLegend.size()) <= room        ? kMazeLegend
                                  : static_cast<int>(kShortMazeLegend.size()) <= room ? kShortMazeLegend
                                                                                      : kCompactMazeLegend;
  grid.put(2, box.height - 1, legend, Ink::kTitle, room);
}

}  // namespace

std::optional<std::array<int, 2>> maze_cell_at(const ExplorerSession& s, const ScreenOptions& o, int column, int row) {
  if (o.width < kMinScreenWidth || o.height < kMinScreenHeight) return std::nullopt;
  const ScreenLayout layout = screen_layout(s.maze(), o);
  const Box& box = layout.maze;
  // The cells fill the box inside its border from (1, 1), clipped to it.
  if (column < 1 || row < 1 || column >= box.width - 1 || row >= box.height - 1) return std::nullopt;
  const maze::Maze& maze = s.maze();
  const int k = layout.rows_per_line;
  const int i = (column - 1) / layout.cell_width, line = row - 1;
  if (i >= maze.width() || line >= merged_lines(maze.height(), k)) return std::nullopt;
  if (k == 1) return std::array<int, 2>{i, maze.height() - 1 - line};
  // The cell the character shows (merge_rows), or, when that is a wall, the line's lowest free cell.
  const CellGrid rows = maze_cells(s, o.unicode, layout.cell_width);
  const int shown = maze.height() - 1 - shown_row(rows, k, line, column - 1);
  if (!maze.is_wall_cell(i, shown)) return std::array<int, 2>{i, shown};
  const int lowest = maze.height() - 1 - lowest_row_of_line(maze.height(), k, line);
  for (int j = lowest; j < std::min(lowest + k, maze.height()); ++j) {
    if (!maze.is_wall_cell(i, j)) return std::array<int, 2>{i, j};
  }
  return std::array<int, 2>{i, lowest};
}

CellGrid compose_screen(const ExplorerSession& s, const InputView& input, const ScreenOptions& o) {
  CellGrid grid(std::max(0, o.width), std::max(0, o.height));
  if (o.width < kMinScreenWidth || o.height < kMinScreenHeight) {
    draw_too_small(grid, o);
    return grid;
  }
  const ScreenLayout layout = screen_layout(s.maze(), o);
  draw_maze_panel(grid, layout, s, o.unicode);
  // Instruction and CEM state.
  draw_instruction_panel(grid, layout.instruction, s, o.unicode);
  const Box& cem = layout.cem;
  const std::string& models = s.models_label();
  draw_box(grid, cem, fitting_title({"CEM - " + models, "CEM - " + models.substr(0, models.find(" (")), "CEM"}, cem.width),
           o.unicode);
  const auto lines = cem_lines(s, cem.width - 4, o.unicode);
  for (size_t k = 0; k < lines.size() && static_cast<int>(k) < cem.height - 2; ++k) {
    const bool status = k + 1 == lines.size();
    grid.put(cem.x + 2, cem.y + 1 + static_cast<int>(k), lines[k], status ? Ink::kTitle : Ink::kDefault, cem.width - 4);
  }
  // Log, and in the wide layout the executed steps.
  const int input_row = o.height - 2, hint_row = o.height - 1;
  if (layout.wide) {
    draw_log(grid, layout.log, s, true, o.unicode, input.log_scroll);
    draw_steps(grid, layout.below, s, o.unicode);
  } else {
    // Under a merged maze the log is a box of its own (when it has the rows for one).
    const bool boxed = layout.rows_per_line > 1 && layout.below.height >= 3;
    draw_log(grid, layout.below, s, boxed, o.unicode, input.log_scroll);
  }
  // Command line, scrolled so that the cursor stays visible.
  const std::string prompt = s.export_progress().second > 0 ? "(exporting) "
                             : s.comparing()                ? "(comparing) "
                             : s.playing()                  ? "(playing) "
                                                            : "> ";
  const int prompt_width = static_cast<int>(prompt.size());
  const int field = o.width - prompt_width - 1;
  std::vector<std::string> glyphs;  // input as code points
  size_t cursor_glyph = 0;
  for (size_t i = 0; i < input.text.size();) {
    if (i == input.cursor) cursor_glyph = glyphs.size();
    const size_t begin = i;
    decode(input.text, i);
    glyphs.push_back(input.text.substr(begin, i - begin));
  }
  if (input.cursor >= input.text.size()) cursor_glyph = glyphs.size();
  const size_t first = cursor_glyph > static_cast<size_t>(field) ? cursor_glyph - static_cast<size_t>(field) : 0;
  grid.put(0, input_row, prompt, Ink::kCommand);
  std::string shown;
  for (size_t k = first; k < glyphs.size() && k < first + static_cast<size_t>(field); ++k) shown += glyphs[k];
  grid.put(prompt_width, input_row, shown, Ink::kDefault, field);
  grid.cursor_column = prompt_width + static_cast<int>(cursor_glyph - first);
  grid.cursor_row = input_row;
  // Key hints, or a notice from the editor (completion candidates).
  grid.put(0, hint_row,
           input.notice.empty() ? "F2 step  F3 exec  F4 play  F5 export  Tab complete  Up/Down history  F1 help  F10 quit"
                                : input.notice,
           input.notice.empty() ? Ink::kDim : Ink::kTitle, o.width);
  return grid;
}

}  // namespace slgp::explorer
