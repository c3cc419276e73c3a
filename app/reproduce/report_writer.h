// Writes the reproduction report of some seed folders: OUT/report.md,
// OUT/report.json and OUT/figures/*.png (and each seed's own figures into
// SEED/figures/). Used by `slgp reproduce` at the end and by `slgp report`.
#pragma once

#include <string>
#include <vector>

namespace slgp::app::reproduce {

struct ReportOptions {
  std::string out;                     // where report.md, report.json and figures/ go
  std::vector<std::string> seed_dirs;  // from find_seed_folders
  bool figures = true;
  bool seed_figures = true;            // also SEED/figures/ from each seed alone
};

// Throws slgp::Error after writing the report when the figures could not be
// rendered (no EGL display), with the renderer's message.
void write_report(const ReportOptions& options);

}  // namespace slgp::app::reproduce
