#include "terminal_check.h"

#include <unistd.h>

#include <cstdlib>
#include <string>

#include <fmt/format.h>

#include "slgp/engine/error.h"

#include <curses.h>
#include <term.h>

namespace slgp::explorer {

void require_cursor_addressing() {
  const char* env = std::getenv("TERM");
  const std::string term = env && *env ? env : "";
  const std::string fallback = "or run the commands without a terminal: `slgp explore --script FILE`";
  if (term.empty()) {
    throw Error(fmt::format("TERM is not set, so the explorer cannot draw: set it (e.g. TERM=xterm-256color), {}",
                            fallback));
  }
  int status = 0;
  if (setupterm(term.c_str(), STDOUT_FILENO, &status) != OK) {
    throw Error(fmt::format("terminfo does not know TERM={} (install ncurses-term, or set TERM=xterm-256color), {}",
                            term, fallback));
  }
  const char* cup = tigetstr(const_cast<char*>("cup"));
  const bool addressable = cup != nullptr && cup != reinterpret_cast<char*>(-1);
  del_curterm(cur_term);
  if (!addressable) {
    throw Error(fmt::format("this terminal (TERM={}) cannot position the cursor, so the explorer would draw on one "
                            "line: use a full terminal (e.g. TERM=xterm-256color), {}",
                            term, fallback));
  }
}

}  // namespace slgp::explorer
