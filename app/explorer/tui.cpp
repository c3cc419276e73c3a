// The ncurses front end of the explorer (see tui.h) and the latency
// measurement that times the same code path on a virtual terminal.
#ifndef NCURSES_WIDECHAR
#define NCURSES_WIDECHAR 1
#endif
#include "slgp/engine/text.h"
#include "explorer/tui.h"

#include <langinfo.h>

#include <algorithm>
#include <chrono>
#include <clocale>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <vector>

#include <curses.h>

#include "explorer/explorer_session.h"
#include "explorer/line_editor.h"
#include "explorer/screen.h"
#include "explorer/terminal_check.h"
#include "slgp/engine/error.h"

namespace slgp::explorer {
namespace {

constexpr const char* kExportMazeFile = "explorer_maze.png";  // F5
constexpr int kPlayFrameMilliseconds = 15;                      // lower bound of a `play` frame, so it can be watched
constexpr int kIdlePollMilliseconds = 200;                      // how often an idle explorer checks for SIGTERM
constexpr int kWheelLogLines = 3;                               // log lines one wheel notch scrolls

// A mouse event: a click on the maze sets the goal (the right button, Ctrl or
// Shift: the start), elsewhere it does nothing; the wheel scrolls the log.
void handle_mouse(ExplorerSession& session, const ScreenOptions& screen, int& log_scroll) {
  MEVENT event;
  if (getmouse(&event) != OK) return;
  if (event.bstate & BUTTON4_PRESSED) {
    log_scroll += kWheelLogLines;
    return;
  }
#ifdef BUTTON5_PRESSED
  if (event.bstate & BUTTON5_PRESSED) {
    log_scroll = std::max(0, log_scroll - kWheelLogLines);
    return;
  }
#endif
  const bool left = event.bstate & (BUTTON1_CLICKED | BUTTON1_PRESSED);
  const bool right = event.bstate & (BUTTON3_CLICKED | BUTTON3_PRESSED);
  if (!left && !right) return;
  const auto cell = maze_cell_at(session, screen, event.x, event.y);
  if (!cell) return;
  const bool start = right || (event.bstate & (BUTTON_CTRL | BUTTON_SHIFT));
  session.click_cell((*cell)[0], (*cell)[1], start);
}

struct InkStyle {
  short foreground;  // -1: the terminal's default
  attr_t attributes;
};

InkStyle style_of(Ink ink) {
  switch (ink) {
    case Ink::kDefault: return {-1, A_NORMAL};
    case Ink::kBorder: return {COLOR_CYAN, A_NORMAL};
    case Ink::kTitle: return {COLOR_YELLOW, A_BOLD};
    case Ink::kDim: return {-1, A_DIM};
    case Ink::kWallAdjacent: return {COLOR_YELLOW, A_DIM};
    case Ink::kWall: return {COLOR_WHITE, A_BOLD};
    case Ink::kGreen: return {COLOR_GREEN, A_BOLD};
    case Ink::kBlue: return {COLOR_BLUE, A_BOLD};
    case Ink::kRed: return {COLOR_RED, A_BOLD};
    case Ink::kYellow: return {COLOR_YELLOW, A_BOLD};
    case Ink::kOtherDoor: return {-1, A_BOLD};
    case Ink::kStartRegion: return {COLOR_CYAN, A_NORMAL};
    case Ink::kGoalRegion: return {COLOR_MAGENTA, A_NORMAL};
    case Ink::kAgent: return {COLOR_YELLOW, A_BOLD | A_REVERSE};
    case Ink::kGoal: return {COLOR_MAGENTA, A_BOLD};
    case Ink::kSample: return {COLOR_BLUE, A_NORMAL};
    case Ink::kElite: return {COLOR_YELLOW, A_NORMAL};
    case Ink::kPlan: return {COLOR_CYAN, A_BOLD};
    case Ink::kPath: return {COLOR_GREEN, A_NORMAL};
    case Ink::kError: return {COLOR_RED, A_BOLD};
    case Ink::kCommand: return {COLOR_CYAN, A_NORMAL};
    case Ink::kGood: return {COLOR_GREEN, A_BOLD};
    case Ink::kBar: return {COLOR_CYAN, A_NORMAL};
    case Ink::kEliteMean: return {COLOR_YELLOW, A_BOLD};
    case Ink::kCompared1: return {COLOR_BLUE, A_BOLD};
    case Ink::kCompared2: return {COLOR_RED, A_BOLD};
    case Ink::kCompared3: return {COLOR_GREEN, A_BOLD};
    case Ink::kCompared4: return {COLOR_MAGENTA, A_BOLD};
    case Ink::kCount: break;
  }
  return {-1, A_NORMAL};
}

// Colour pairs (one per ink) and attributes; without colours only the
// attributes that keep things legible (bold, reverse for the agent).
class Painter {
 public:
  explicit Painter(bool color) : color_(color) {
    if (!color_) return;
    start_color();
    use_default_colors();
    for (int k = 0; k < static_cast<int>(Ink::kCount); ++k) {
      init_pair(static_cast<short>(k + 1), style_of(static_cast<Ink>(k)).foreground, -1);
    }
  }

  void draw(const CellGrid& grid) {
    erase();
    cchar_t cell;
    wchar_t text[2] = {0, 0};
    for (int row = 0; row < grid.height(); ++row) {
      for (int col = 0; col < grid.width(); ++col) {
        const Cell& c = grid.at(col, row);
        // The bottom-right cell would scroll some terminals.
        if (row == grid.height() - 1 && col == grid.width() - 1) continue;
        const InkStyle style = style_of(c.ink);
        text[0] = static_cast<wchar_t>(c.glyph);
        const attr_t attributes = color_ ? style.attributes : (style.attributes & (A_BOLD | A_REVERSE));
        setcchar(&cell, text, attributes, color_ ? static_cast<short>(static_cast<int>(c.ink) + 1) : 0, nullptr);
        mvadd_wch(row, col, &cell);
      }
    }
    if (grid.cursor_row >= 0) {
      curs_set(1);
      move(grid.cursor_row, grid.cursor_column);
    } else {
      curs_set(0);
    }
    refresh();
  }

 private:
  bool color_;
};

bool locale_is_utf8() {
  const char* codeset = nl_langinfo(CODESET);
  return codeset && (std::strcmp(codeset, "UTF-8") == 0 || std::strcmp(codeset, "utf8") == 0);
}

struct CursesSession {
  CursesSession() {
    initscr();
    raw();
    noecho();
    nonl();
    keypad(stdscr, TRUE);
    set_escdelay(25);
    // Clicks set the goal (button 3 or Ctrl/Shift: the start); the wheel scrolls the log.
    mousemask(BUTTON1_CLICKED | BUTTON1_PRESSED | BUTTON3_CLICKED | BUTTON3_PRESSED | BUTTON4_PRESSED |
                  BUTTON5_PRESSED | BUTTON_CTRL | BUTTON_SHIFT,
              nullptr);
    mouseinterval(0);  // a press is a click at once, no waiting for the release
  }
  ~CursesSession() { endwin(); }
};

double since_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t index = std::min(values.size() - 1, static_cast<size_t>(p * static_cast<double>(values.size() - 1) + 0.5));
  return values[index];
}

}  // namespace

int run_tui(ExplorerSession& session, const TuiOptions& options) {
  std::setlocale(LC_ALL, "");
  const bool unicode = !options.ascii && locale_is_utf8();
  require_cursor_addressing();  // before initscr(), which would exit or draw on one line
  CursesSession curses;
  const bool color = has_colors() && !options.no_color && !std::getenv("NO_COLOR");
  Painter painter(color);
  LineEditor editor;
  std::string notice;
  int log_scroll = 0;
  auto run_line = [&](const std::string& line) {
    notice.clear();
    log_scroll = 0;
    const CommandResult r = session.execute(line, /*interactive=*/true);
    return !r.quit;
  };
  bool running = true;
  auto cancelled = [&] { return options.cancel && options.cancel->cancelled(); };
  while (running && !cancelled()) {
    ScreenOptions screen{COLS, LINES, unicode};
    log_scroll = std::clamp(log_scroll, 0, std::max(0, static_cast<int>(session.log().size()) - 1));
    painter.draw(compose_screen(session, {editor.text(), editor.cursor(), notice, log_scroll}, screen));
    wint_t key = 0;
    int kind = 0;
    if (session.playing()) {
      timeout(0);
      kind = get_wch(&key);
      if (kind == ERR || (kind == KEY_CODE_YES && key == KEY_RESIZE)) {
        const auto frame = std::chrono::steady_clock::now();
        session.play_step();
        const int left = kPlayFrameMilliseconds - static_cast<int>(since_ms(frame));
        if (left > 0) napms(left);
        continue;
      }
      session.stop_play();  // any other key stops; it is not typed
      continue;
    }
    timeout(options.cancel ? kIdlePollMilliseconds : -1);
    kind = get_wch(&key);
    if (kind == ERR) continue;  // no key (or a signal): the loop checks `cancel` and redraws
    if (kind == KEY_CODE_YES) {
      switch (key) {
        case KEY_RESIZE: break;  // redrawn at the top of the loop from COLS and LINES
        case KEY_UP: editor.history_up(); break;
        case KEY_DOWN: editor.history_down(); break;
        case KEY_LEFT: editor.left(); break;
        case KEY_RIGHT: editor.right(); break;
        case KEY_HOME: editor.home(); break;
        case KEY_END: editor.end(); break;
        case KEY_BACKSPACE: editor.backspace(); break;
        case KEY_DC: editor.delete_forward(); break;
        case KEY_PPAGE: log_scroll += std::max(1, LINES / 2); break;
        case KEY_NPAGE: log_scroll = std::max(0, log_scroll - std::max(1, LINES / 2)); break;
        case KEY_MOUSE: handle_mouse(session, screen, log_scroll); break;
        case KEY_ENTER: running = run_line(editor.submit()); break;
        default:
          if (key == static_cast<wint_t>(KEY_F(1))) running = run_line("help");
          else if (key == static_cast<wint_t>(KEY_F(2))) running = run_line("step");
          else if (key == static_cast<wint_t>(KEY_F(3))) running = run_line("exec");
          else if (key == static_cast<wint_t>(KEY_F(4))) running = run_line("play");
          else if (key == static_cast<wint_t>(KEY_F(5))) running = run_line(std::string("export maze ") + kExportMazeFile);
          else if (key == static_cast<wint_t>(KEY_F(10))) running = false;
          break;
      }
      continue;
    }
    switch (key) {
      case L'\r':
      case L'\n': running = run_line(editor.submit()); break;
      case L'\t': {
        const auto candidates = editor.complete(session);
        notice.clear();
        for (const auto& c : candidates) notice += (notice.empty() ? "" : "  ") + c;
        break;
      }
      case 127:
      case 8: editor.backspace(); break;
      case 1: editor.home(); break;                 // Ctrl-A
      case 5: editor.end(); break;                  // Ctrl-E
      case 11: editor.kill_to_end(); break;         // Ctrl-K
      case 21: editor.kill_line(); break;           // Ctrl-U
      case 23: editor.kill_word_backward(); break;  // Ctrl-W
      case 2: editor.left(); break;                 // Ctrl-B
      case 6: editor.right(); break;                // Ctrl-F
      case 16: editor.history_up(); break;          // Ctrl-P
      case 14: editor.history_down(); break;        // Ctrl-N
      case 12: clearok(stdscr, TRUE); break;        // Ctrl-L
      case 3: running = false; break;               // Ctrl-C
      case 4:                                       // Ctrl-D: quit on an empty line
        if (editor.text().empty()) running = false;
        else editor.delete_forward();
        break;
      case 27: break;  // a lone Escape
      default:
        if (key >= 32) editor.insert(slgp::text::encode_utf8(static_cast<char32_t>(key)));
        break;
    }
  }
  return cancelled() ? 130 : 0;  // 130: stopped by a signal, as the other commands report it
}

LatencyReport measure_latency(ExplorerSession& session, int repetitions, int width, int height) {
  LatencyReport report;
  report.repetitions = repetitions;
  report.width = width;
  report.height = height;
  std::setlocale(LC_ALL, "");
  // A virtual terminal of the requested size whose output goes nowhere.
  FILE* out = std::fopen("/dev/null", "w");
  FILE* in = std::fopen("/dev/null", "r");
  SCREEN* screen = nullptr;
  if (out && in) {
    const char* term = std::getenv("TERM");
    std::string name = term && *term && std::strcmp(term, "dumb") != 0 ? term : "xterm-256color";
    use_env(FALSE);  // the size comes from resize_term below, not from the real terminal
    screen = newterm(name.c_str(), out, in);
    if (screen) resize_term(height, width);
  }
  report.with_curses = screen != nullptr;
  std::optional<Painter> painter;
  if (screen) painter.emplace(has_colors());
  std::vector<double> total, step, compose, draw;
  for (int k = 0; k < repetitions; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const CommandResult r = session.execute("step", true);
    if (!r.ok) throw Error("the measured `step` failed: " + (r.lines.empty() ? std::string() : r.lines.back().text));
    const auto t1 = std::chrono::steady_clock::now();
    const CellGrid grid = compose_screen(session, {"step", 4, ""}, {width, height, true});
    const auto t2 = std::chrono::steady_clock::now();
    if (painter) painter->draw(grid);
    const auto t3 = std::chrono::steady_clock::now();
    step.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    compose.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    draw.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
    total.push_back(std::chrono::duration<double, std::milli>(t3 - t0).count());
  }
  if (screen) {
    endwin();
    delscreen(screen);
  }
  if (out) std::fclose(out);
  if (in) std::fclose(in);
  report.median_ms = percentile(total, 0.5);
  report.p95_ms = percentile(total, 0.95);
  report.max_ms = total.empty() ? 0 : *std::max_element(total.begin(), total.end());
  report.step_median_ms = percentile(step, 0.5);
  report.compose_median_ms = percentile(compose, 0.5);
  report.draw_median_ms = percentile(draw, 0.5);
  return report;
}

}  // namespace slgp::explorer
