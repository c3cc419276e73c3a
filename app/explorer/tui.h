// The explorer's ncurses front end: reads keys, edits the command line,
// hands finished lines to the session, and copies the composed screen
// (screen.h) to the terminal — with colours when the terminal has them,
// glyphs alone otherwise. Drawing happens only from state, after input.
#pragma once

#include <string>

#include "slgp/engine/progress.h"

namespace slgp::explorer {

class ExplorerSession;

struct TuiOptions {
  bool ascii = false;     // no Unicode box drawing, bars or sparklines
  bool no_color = false;  // also set by $NO_COLOR
  // Set by the program's SIGTERM/SIGINT handler: the explorer restores the
  // terminal and returns (polled between keys and between played steps).
  const CancelToken* cancel = nullptr;
};

// Runs until `quit` (or F10, Ctrl-C, Ctrl-D on an empty line, or `cancel`).
// Returns the exit status.
int run_tui(ExplorerSession& session, const TuiOptions& options);

// Keypress-to-screen latency of a CEM step: the interpreter's `step`, the
// screen's composition and ncurses's update of a virtual terminal (written to
// /dev/null), repeated `repetitions` times.
struct LatencyReport {
  int repetitions = 0, width = 0, height = 0;
  bool with_curses = false;  // false: no terminfo entry, composition only
  double median_ms = 0, p95_ms = 0, max_ms = 0;
  double step_median_ms = 0, compose_median_ms = 0, draw_median_ms = 0;
};
LatencyReport measure_latency(ExplorerSession& session, int repetitions, int width, int height);

}  // namespace slgp::explorer
