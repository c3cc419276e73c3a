// Script mode (see script_mode.h): the same interpreter as the TUI, printed.
#include "explorer/script_mode.h"

#include <istream>
#include <ostream>
#include <string>

#include "explorer/explorer_session.h"

namespace slgp::explorer {

int run_script(ExplorerSession& session, std::istream& in, std::ostream& out) {
  // The start-up lines (models, method) open the transcript.
  for (const LogLine& line : session.log()) out << line.text << "\n";
  int status = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const CommandResult result = session.execute(line, /*interactive=*/false);
    for (const LogLine& l : result.lines) out << l.text << "\n";
    out.flush();
    if (!result.ok) status = 1;
    if (result.quit) break;
  }
  return status;
}

}  // namespace slgp::explorer
