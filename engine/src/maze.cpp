// Map files (maze.h, docs/MAPS.md): a line-oriented header, then the grid.
#include "slgp/engine/maze.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::maze {
namespace {

constexpr int kMaxSide = 200;  // cells per side: larger maps are refused before anything is allocated

// One meaningful line of the file and where it was.
struct Line {
  int number = 0;
  std::string text;
};

std::vector<std::string> words_of(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// Reports problems with the file's name and the line.
struct Problems {
  const std::string& source;
  [[noreturn]] void at(int line, const std::string& what) const {
    throw Error(fmt::format("{}:{}: {}", source, line, what));
  }
  [[noreturn]] void whole(const std::string& what) const { throw Error(fmt::format("{}: {}", source, what)); }
};

double number(const Problems& p, const Line& line, const std::string& word, const std::string& what) {
  double v = 0;
  const auto [end, ec] = std::from_chars(word.data(), word.data() + word.size(), v);
  if (ec != std::errc() || end != word.data() + word.size() || !std::isfinite(v)) {
    p.at(line.number, fmt::format("{} must be a finite decimal number (got '{}')", what, word));
  }
  return v;
}

Region parse_region(const Problems& p, const Line& line, const std::vector<std::string>& w) {
  if (w.size() != 5) p.at(line.number, fmt::format("'{}' takes four numbers: x_min x_max y_min y_max", w[0]));
  Region r{static_cast<float>(number(p, line, w[1], w[0] + " x_min")),
           static_cast<float>(number(p, line, w[2], w[0] + " x_max")),
           static_cast<float>(number(p, line, w[3], w[0] + " y_min")),
           static_cast<float>(number(p, line, w[4], w[0] + " y_max"))};
  if (!(r.x_min < r.x_max && r.y_min < r.y_max)) {
    p.at(line.number, fmt::format("the {} region is empty: x_min < x_max and y_min < y_max are needed", w[0]));
  }
  return r;
}

void parse_physics(const Problems& p, const Line& line, const std::vector<std::string>& w, Physics& physics) {
  if (w.size() % 2 != 1) p.at(line.number, "'physics' takes pairs: name value ...");
  for (size_t k = 1; k + 1 < w.size(); k += 2) {
    const std::string& key = w[k];
    const double v = number(p, line, w[k + 1], key);
    auto check = [&](bool ok, const char* range) {
      if (!ok) p.at(line.number, fmt::format("physics {} must be {} (got {})", key, range, w[k + 1]));
    };
    if (key == "dt") check(v > 0 && v <= 1, "in (0, 1]"), physics.dt = static_cast<float>(v);
    else if (key == "damping") check(v > 0 && v < 1, "in (0, 1)"), physics.damping = static_cast<float>(v);
    else if (key == "action_gain") check(v > 0 && v <= 10, "in (0, 10]"), physics.action_gain = static_cast<float>(v);
    else if (key == "radius") check(v > 0 && v < 0.5, "in (0, 0.5)"), physics.radius = static_cast<float>(v);
    else if (key == "success_radius") check(v > 0, "positive"), physics.success_radius = static_cast<float>(v);
    else if (key == "max_steps") {
      check(v >= 1 && v <= 100000 && v == std::floor(v), "a whole number from 1 to 100,000");
      physics.max_steps = static_cast<int>(v);
    } else {
      p.at(line.number, fmt::format("unknown physics constant '{}' (known: dt, damping, action_gain, radius, "
                                    "success_radius, max_steps)",
                                    key));
    }
  }
}

std::vector<std::string> parse_palette(const Problems& p, const Line& line, const std::vector<std::string>& w) {
  if (w.size() < 2) p.at(line.number, "'palette' needs at least one colour name");
  std::vector<std::string> palette(w.begin() + 1, w.end());
  for (size_t a = 0; a < palette.size(); ++a) {
    const std::string& c = palette[a];
    if (!std::all_of(c.begin(), c.end(), [](char ch) { return ch >= 'a' && ch <= 'z'; })) {
      p.at(line.number, fmt::format("colour names are lower-case letters (got '{}')", c));
    }
    for (size_t b = 0; b < a; ++b) {
      if (palette[b][0] == c[0]) {
        p.at(line.number, fmt::format("'{}' and '{}' start with the same letter, which marks their door cells in "
                                      "the grid: rename one",
                                      palette[b], c));
      }
    }
  }
  return palette;
}

// `name NAME`: one word that map_name_problem accepts.
std::string parse_name(const Problems& p, const Line& line, const std::vector<std::string>& w) {
  if (w.size() != 2) p.at(line.number, "'name' takes one word: name NAME");
  if (const auto problem = map_name_problem(w[1])) p.at(line.number, *problem);
  return w[1];
}

}  // namespace

std::optional<std::string> map_name_problem(std::string_view name) {
  if (name.empty()) return "a map name cannot be empty";
  if (name.size() > kMaxMapNameLength) {
    return fmt::format("a map name has at most {} characters (this one has {})", kMaxMapNameLength, name.size());
  }
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
                    c == '_' || c == '.';
    if (!ok) return "a map name is ASCII letters, digits, '-', '_' and '.' only";
  }
  return std::nullopt;
}

// The grid and its checks, once the header is read.
class MapBuilder {
 public:
  MapBuilder(Maze& maze, const Problems& problems) : m_(maze), p_(problems) {}

  void read_grid(const std::vector<Line>& rows) {
    if (rows.empty()) p_.whole("the map has no grid rows after 'grid'");
    const int h = static_cast<int>(rows.size()), w = static_cast<int>(rows.front().text.size());
    if (h < 3 || w < 3 || h > kMaxSide || w > kMaxSide) {
      p_.at(rows.front().number, fmt::format("the grid is {} × {} cells; 3 to {} per side are accepted", w, h,
                                             kMaxSide));
    }
    m_.width_ = w;
    m_.height_ = h;
    m_.wall_.assign(static_cast<size_t>(w * h), 0);
    m_.door_color_.assign(static_cast<size_t>(w * h), -1);
    for (int r = 0; r < h; ++r) {
      const Line& line = rows[static_cast<size_t>(r)];
      if (static_cast<int>(line.text.size()) != w) {
        p_.at(line.number, fmt::format("this grid row has {} cells, the first has {}: every row needs the same "
                                       "width",
                                       line.text.size(), w));
      }
      const int j = h - 1 - r;  // the file lists the top row first
      for (int i = 0; i < w; ++i) read_cell(line, i, j);
    }
  }

  void find_walls(int first_grid_line) {
    for (int j = 1; j + 1 < m_.height_; ++j) {
      bool has_free = false, has_door = false;
      for (int i = 1; i + 1 < m_.width_; ++i) {
        has_free = has_free || (!wall(i, j) && color(i, j) < 0);
        has_door = has_door || color(i, j) >= 0;
      }
      const int line = first_grid_line + (m_.height_ - 1 - j);
      if (has_door && has_free) {
        p_.at(line, "door cells stand in a row with free cells: doors belong to wall rows (only '#' and door "
                    "letters between the borders)");
      }
      if (!has_free && !has_door) {
        p_.at(line, "this wall row has no door: the rooms on either side would not connect");
      }
      if (has_door) add_wall(j, line);
    }
    if (m_.walls_.empty()) p_.whole("the grid has no wall row with doors (a row of '#' and door letters)");
  }

  void check_doors_connect(int first_grid_line) {
    for (const Wall& wall : m_.walls_) {
      for (const Door& d : wall.doors) {
        bool through = false;
        for (int i = d.first_column; i < d.first_column + d.width; ++i) {
          through = through || (!m_.is_wall_cell(i, wall.row - 1) && !m_.is_wall_cell(i, wall.row + 1));
        }
        if (!through) {
          p_.at(first_grid_line + (m_.height_ - 1 - wall.row),
                fmt::format("the {} door of this wall has walls directly above or below every cell: no route "
                            "can pass it",
                            m_.palette_[static_cast<size_t>(d.color)]));
        }
      }
    }
    check_connected();
  }

  void check_region(const Region& r, const char* what, bool below_first_wall, int line) {
    if (r.x_min < 0 || r.y_min < 0 || r.x_max > m_.width_ || r.y_max > m_.height_) {
      p_.at(line, fmt::format("the {} region lies outside the {} × {} grid", what, m_.width_, m_.height_));
    }
    for (int j = static_cast<int>(std::floor(r.y_min)); j < static_cast<int>(std::ceil(r.y_max)); ++j) {
      for (int i = static_cast<int>(std::floor(r.x_min)); i < static_cast<int>(std::ceil(r.x_max)); ++i) {
        if (m_.is_wall_cell(i, j) || m_.door_color_at(i, j) >= 0) {
          p_.at(line, fmt::format("the {} region covers the wall or door cell ({}, {})", what, i, j));
        }
      }
    }
    const bool ok = below_first_wall ? r.y_max <= m_.walls_.front().row : r.y_min >= m_.walls_.back().row + 1;
    if (!ok) {
      p_.at(line, fmt::format("the {} region must lie {} (routes go upward through every wall)", what,
                              below_first_wall ? "below the lowest wall" : "above the highest wall"));
    }
  }

  void mark_adjacency() {
    m_.wall_adjacent_.assign(m_.wall_.size(), 0);
    for (int j = 0; j < m_.height_; ++j) {
      for (int i = 0; i < m_.width_; ++i) {
        if (wall(i, j)) continue;
        bool adjacent = false;
        for (int dj = -1; dj <= 1; ++dj) {
          for (int di = -1; di <= 1; ++di) {
            const int ni = i + di, nj = j + dj;
            if (ni >= 0 && nj >= 0 && ni < m_.width_ && nj < m_.height_) adjacent = adjacent || wall(ni, nj);
          }
        }
        m_.wall_adjacent_[index(i, j)] = adjacent;
      }
    }
  }

 private:
  size_t index(int i, int j) const { return static_cast<size_t>(j * m_.width_ + i); }
  bool wall(int i, int j) const { return m_.wall_[index(i, j)] != 0; }
  int color(int i, int j) const { return m_.door_color_[index(i, j)]; }

  void read_cell(const Line& line, int i, int j) {
    const char c = line.text[static_cast<size_t>(i)];
    const bool border = i == 0 || j == 0 || i == m_.width_ - 1 || j == m_.height_ - 1;
    if (c == '#') {
      m_.wall_[index(i, j)] = 1;
      return;
    }
    if (border) p_.at(line.number, fmt::format("cell {} of this row is on the border and must be '#'", i));
    if (c == '.') return;
    for (size_t k = 0; k < m_.palette_.size(); ++k) {
      if (m_.palette_[k][0] == c) {
        m_.door_color_[index(i, j)] = static_cast<int8_t>(k);
        return;
      }
    }
    p_.at(line.number, fmt::format("'{}' is neither '#', '.' nor the first letter of a palette colour ({})", c,
                                   fmt::join(m_.palette_, ", ")));
  }

  void add_wall(int j, int line) {
    Wall wall{j, {}};
    for (int i = 1; i + 1 < m_.width_;) {
      const int c = color(i, j);
      if (c < 0) {
        ++i;
        continue;
      }
      int end = i;
      while (end < m_.width_ - 1 && color(end, j) == c) ++end;
      for (const Door& other : wall.doors) {
        if (other.color == c) {
          p_.at(line, fmt::format("two {} doors in one wall: each door of a wall needs its own colour, which "
                                  "instructions name",
                                  m_.palette_[static_cast<size_t>(c)]));
        }
      }
      wall.doors.push_back({static_cast<int>(m_.walls_.size()), static_cast<int>(wall.doors.size()), c, i, end - i});
      i = end;
    }
    if (!m_.walls_.empty() && m_.walls_.back().row == j - 1) {
      p_.at(line, "two wall rows touch: a room of at least one row must separate walls");
    }
    m_.walls_.push_back(std::move(wall));
  }

  // Every free cell (doors included) is reachable from every other, 4-connected.
  void check_connected() {
    std::vector<uint8_t> seen(m_.wall_.size(), 0);
    std::vector<std::pair<int, int>> todo;
    int free_cells = 0, first_i = -1, first_j = -1;
    for (int j = 0; j < m_.height_; ++j) {
      for (int i = 0; i < m_.width_; ++i) {
        if (wall(i, j)) continue;
        ++free_cells;
        if (first_i < 0) first_i = i, first_j = j;
      }
    }
    todo.push_back({first_i, first_j});
    seen[index(first_i, first_j)] = 1;
    int reached = 0;
    while (!todo.empty()) {
      const auto [i, j] = todo.back();
      todo.pop_back();
      ++reached;
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{0, 1}, std::pair{0, -1}}) {
        const int ni = i + di, nj = j + dj;
        if (ni < 0 || nj < 0 || ni >= m_.width_ || nj >= m_.height_ || wall(ni, nj) || seen[index(ni, nj)]) continue;
        seen[index(ni, nj)] = 1;
        todo.push_back({ni, nj});
      }
    }
    if (reached != free_cells) {
      p_.whole(fmt::format("{} of the {} free cells cannot be reached from the others: every room must connect "
                           "through doors",
                           free_cells - reached, free_cells));
    }
  }

  Maze& m_;
  const Problems& p_;
};

Maze Maze::parse(std::string_view text, const std::string& source) {
  const Problems p{source};
  Maze m;
  m.hash_ = checksum64(text.data(), text.size());
  m.text_ = std::string(text);
  std::vector<Line> header, grid;
  int grid_line = 0;
  {
    std::istringstream in{std::string(text)};
    std::string raw;
    for (int number = 1; std::getline(in, raw); ++number) {
      if (!raw.empty() && raw.back() == '\r') raw.pop_back();
      const auto first = raw.find_first_not_of(" \t");
      if (grid_line == 0) {
        const std::vector<std::string> words = words_of(raw);  // any whitespace separates, \v and \f too
        if (words.empty() || words[0][0] == '#') continue;      // blank or comment
        if (words == std::vector<std::string>{"grid"}) {
          grid_line = number + 1;
          continue;
        }
        header.push_back({number, raw});
      } else if (first != std::string::npos) {
        if (!grid.empty() && grid.back().number != number - 1) p.at(number, "a blank line inside the grid");
        grid.push_back({number, raw.substr(0, raw.find_last_not_of(" \t") + 1)});
      }
    }
  }
  if (header.empty() || words_of(header.front().text) != std::vector<std::string>{"slgp-map", "1"}) {
    p.whole(fmt::format("not a map of this version: the first line must be 'slgp-map {}'", kFormatVersion));
  }
  bool has_palette = false, has_start = false, has_goal = false;
  int start_line = 0, goal_line = 0;
  for (size_t k = 1; k < header.size(); ++k) {
    const Line& line = header[k];
    const std::vector<std::string> w = words_of(line.text);
    if (w[0] == "name") m.name_ = parse_name(p, line, w);
    else if (w[0] == "palette") m.palette_ = parse_palette(p, line, w), has_palette = true;
    else if (w[0] == "physics") parse_physics(p, line, w, m.physics_);
    else if (w[0] == "start") m.start_ = parse_region(p, line, w), has_start = true, start_line = line.number;
    else if (w[0] == "goal") m.goal_ = parse_region(p, line, w), has_goal = true, goal_line = line.number;
    else p.at(line.number, fmt::format("unknown line '{}' (known: name, palette, physics, start, goal, grid)", w[0]));
  }
  if (m.name_.empty()) p.whole("the map has no 'name NAME' line");
  if (!has_palette) p.whole("the map has no 'palette' line naming its door colours");
  if (!has_start || !has_goal) p.whole("the map needs a 'start' and a 'goal' region");
  if (grid_line == 0) p.whole("the map has no 'grid' line followed by the grid");
  MapBuilder b(m, p);
  b.read_grid(grid);
  b.find_walls(grid.front().number);
  b.check_doors_connect(grid.front().number);
  b.check_region(m.start_, "start", true, start_line);
  b.check_region(m.goal_, "goal", false, goal_line);
  b.mark_adjacency();
  return m;
}

Maze Maze::load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read the map {}: check the path (bundled maps are in assets/maps/)", path));
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

bool Maze::is_wall_cell(int i, int j) const {
  if (i < 0 || j < 0 || i >= width_ || j >= height_) return true;
  return wall_[static_cast<size_t>(j * width_ + i)] != 0;
}

bool Maze::is_wall_adjacent_cell(int i, int j) const {
  if (i < 0 || j < 0 || i >= width_ || j >= height_) return false;
  return wall_adjacent_[static_cast<size_t>(j * width_ + i)] != 0;
}

int Maze::door_color_at(int i, int j) const {
  if (i < 0 || j < 0 || i >= width_ || j >= height_) return -1;
  return door_color_[static_cast<size_t>(j * width_ + i)];
}

int Maze::route_count() const {
  int n = 1;
  for (const Wall& w : walls_) n *= static_cast<int>(w.doors.size());
  return n;
}

}  // namespace slgp::maze
