// Whether the terminal on stdout can run the full-screen explorer: terminfo
// must know TERM and the terminal must position the cursor (TERM=dumb cannot).
// Kept apart from tui.cpp because <term.h> defines macros (lines, columns, ...).
#pragma once

namespace slgp::explorer {

// Throws slgp::Error saying what is wrong and what to do.
void require_cursor_addressing();

}  // namespace slgp::explorer
