// The report files and figures of a set of seed folders.
#include "report_writer.h"

#include <chrono>
#include <filesystem>

#include <fmt/format.h>

#include "../cli_common.h"
#include "figures.h"
#include "json_files.h"
#include "report.h"
#include "slgp/engine/error.h"

namespace slgp::app::reproduce {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

}  // namespace

void write_report(const ReportOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  Report report = build_report(o.seed_dirs);
  std::string figures_md = "## Figures\n\n";
  std::string error;
  json files = json::array();
  if (o.figures) {
    const FiguresWritten written = render_figures(build_figures(o.seed_dirs, report.json), o.out + "/figures");
    error = written.error;
    for (const std::string& f : written.files) {
      const std::string name = fs::path(f).filename().string();
      files.push_back("figures/" + name);
      figures_md += fmt::format("![{}](figures/{})\n\n", name, name);
    }
    if (error.empty() && o.seed_figures && o.seed_dirs.size() > 1) {
      for (const std::string& dir : o.seed_dirs) {
        const Report one = build_report({dir});
        const FiguresWritten w = render_figures(build_figures({dir}, one.json), dir + "/figures");
        if (!w.error.empty()) error = w.error;
      }
    }
    if (!error.empty()) figures_md += "Figures were not rendered: " + error + "\n\n";
  } else {
    figures_md += "Figures were not requested (--no-figures).\n\n";
  }
  report.json["figures"] = files;
  report.json["figures_error"] = error.empty() ? json(nullptr) : json(error);
  write_text_file(o.out + "/report.md", report.markdown + figures_md);
  write_json_file(o.out + "/report.json", report.json);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  fmt::print("wrote {}/report.md, {}/report.json and {} figures into {}/figures ({} seed folder{}, {})\n", o.out,
             o.out, files.size(), o.out, o.seed_dirs.size(), o.seed_dirs.size() == 1 ? "" : "s",
             format_duration(seconds));
  if (!report.missing.empty()) {
    fmt::print("note: {} outputs are missing (listed at the top of report.md)\n", report.missing.size());
  }
  if (!error.empty()) {
    throw Error(fmt::format("the figures could not be rendered ({}); the tables are in {}/report.md", error, o.out));
  }
}

}  // namespace slgp::app::reproduce
