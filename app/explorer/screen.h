// The explorer's screen as plain data: a grid of character cells, each with a
// glyph and an ink (what it depicts), composed from the session's state by
// compose_screen(). No ncurses here — the TUI copies the grid to the terminal
// (mapping inks to colours, or to nothing without colours), and tests and
// `--measure` inspect it directly.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slgp::explorer {

class ExplorerSession;

enum class Ink : uint8_t {
  kDefault,
  kBorder,
  kTitle,
  kDim,
  kWallAdjacent,
  kWall,
  kGreen,
  kBlue,
  kRed,
  kYellow,     // yellow doors
  kOtherDoor,  // doors of a palette colour without an ink of its own (the glyph names it)
  kStartRegion,
  kGoalRegion,
  kAgent,
  kGoal,
  kSample,
  kElite,
  kPlan,
  kPath,
  kError,
  kCommand,
  kGood,
  kBar,
  kEliteMean,
  kCompared1,  // the paths of a `compare`, one ink per method (then the inks repeat)
  kCompared2,
  kCompared3,
  kCompared4,
  kCount,
};

struct Cell {
  char32_t glyph = U' ';
  Ink ink = Ink::kDefault;
  bool operator==(const Cell&) const = default;
};

class CellGrid {
 public:
  CellGrid() = default;
  CellGrid(int width, int height) : width_(width), height_(height), cells_(static_cast<size_t>(width * height)) {}
  int width() const { return width_; }
  int height() const { return height_; }
  Cell& at(int column, int row) { return cells_[static_cast<size_t>(row * width_ + column)]; }
  const Cell& at(int column, int row) const { return cells_[static_cast<size_t>(row * width_ + column)]; }
  bool contains(int column, int row) const { return column >= 0 && row >= 0 && column < width_ && row < height_; }
  // Writes UTF-8 text from (column, row), clipped to `max_columns` and the
  // grid (control characters and invalid bytes become '?'). Returns the columns written.
  int put(int column, int row, std::string_view text, Ink ink, int max_columns = 1 << 30);
  void put_glyph(int column, int row, char32_t glyph, Ink ink);
  // Row `row` as UTF-8 (trailing spaces kept).
  std::string row_text(int row) const;
  // The whole grid as text lines, trailing spaces removed (for tests and transcripts).
  std::string text() const;

  int cursor_column = -1, cursor_row = -1;  // where the terminal cursor goes (-1: hidden)

 private:
  int width_ = 0, height_ = 0;
  std::vector<Cell> cells_;
};


// The command line as the front end holds it.
struct InputView {
  std::string text;
  size_t cursor = 0;   // byte offset in text
  std::string notice;  // shown on the key-hint line (e.g. completion candidates)
  int log_scroll = 0;  // log lines hidden below the view (the wheel, PageUp/PageDown); 0: the newest at the bottom
};

struct ScreenOptions {
  int width = 120, height = 40;
  bool unicode = true;  // box drawing, bars and sparklines; ASCII otherwise
};

// The smallest terminal the layout fits: the classic 80 x 24.
inline constexpr int kMinScreenWidth = 80, kMinScreenHeight = 24;

// The session's maze (`cell_width` columns per maze cell, row 0 at the top:
// 38 x 19 for ColorDoor) with the doors, regions, this iteration's samples
// and elites, the best plan, the executed path, the start, the goal and the
// agent. The screen takes one column per cell when two would not leave the
// instruction and CEM panels their width, and `rows_per_line` maze rows per
// screen row when the maze is taller than the rows there are (2 for a
// 31-row map at 80 x 24): the rows pair from the bottom (y = 0 and 1 share a
// line), each character showing the more important of its cells: agent >
// goal > start > plan > path > compared paths > doors > walls > elites >
// elite mean > samples > start/goal region > wall-adjacent > free (the
// lower cell on a tie).
CellGrid maze_cells(const ExplorerSession& session, bool unicode, int cell_width = 2, int rows_per_line = 1);
// The CEM state panel's lines (method, iteration, mode, α, τ, N, K, safe
// mass sparkline, costs, feasible count, fallback, ms per iteration).
std::vector<std::string> cem_lines(const ExplorerSession& session, int width, bool unicode = false);
// The executed steps of the episode: a summary line (unsafe steps, collisions,
// fallbacks, the lowest plan safety), a column header and the last `rows`
// steps, oldest first (`rows` < 0: every step). The wide layout's steps
// panel and `show steps` print these.
std::vector<std::string> step_lines(const ExplorerSession& session, int rows);
// Safe mass values in [0, 1] as a sparkline of `width` glyphs at most (the latest values).
std::string sparkline(const std::vector<double>& values, int width, bool unicode);

// Sparkline of any values, scaled from their minimum (lowest glyph) to their maximum.
std::string scaled_sparkline(const std::vector<double>& values, int width, bool unicode);

// The maze cell (i, j), maze coordinates, y up) under a screen position of
// compose_screen's layout, or nullopt when it is not on the maze panel's cells.
// On a line of merged rows it is the cell whose character the line shows
// (the agent's cell under '@'), or, when that is a wall, the lowest cell of
// the line that is not (a click sets a goal or a start on a free cell; the
// lowest when all are walls).
std::optional<std::array<int, 2>> maze_cell_at(const ExplorerSession& session, const ScreenOptions& options,
                                               int column, int row);

// The whole screen: maze, instruction and match, CEM state, log, command
// line and key hints (from kWideLayoutWidth columns on, the log gets its own
// column and the executed steps fill the space under the maze); or, below kMinScreen*, a message asking for a larger terminal.
CellGrid compose_screen(const ExplorerSession& session, const InputView& input, const ScreenOptions& options);

}  // namespace slgp::explorer
