// Script mode: the explorer's interpreter without a terminal. Reads one
// command or instruction per line (blank lines and lines starting with '#'
// are skipped), echoes it as "> line" and prints what it added to the log —
// a transcript for users' scripts and for tests. `quit` ends the script.
#pragma once

#include <iosfwd>

namespace slgp::explorer {

class ExplorerSession;

// Returns the exit status: 0 when every command succeeded, 1 when any failed
// (its error is in the transcript; the script goes on after it).
int run_script(ExplorerSession& session, std::istream& in, std::ostream& out);

}  // namespace slgp::explorer
