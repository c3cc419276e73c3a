// The reproduction report: reads the outputs of one or more seed folders
// (DIR/seed-S/, written by the pipeline or by independent jobs) and builds
// every table of the paper next to the paper's numbers — Table 1 (selection
// bias), Table 2 (all methods) with route accuracy on the route-episode
// protocol, Table 3 (ablations with the minimum safe mass), Table 4 (sample
// complexity), Table 6 (c_w × τ) and the world-model quality of Appendix E —
// as mean ± std over the seeds, with a column saying where and why ours
// differs. Written as report.md and report.json; figures.h draws the figures
// from the same data.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace slgp::app::reproduce {

// The seed folders under the given folders: each DIR/seed-* that has a
// profile.json, or DIR itself when it has one. Throws slgp::Error when none is found.
std::vector<std::string> find_seed_folders(const std::vector<std::string>& dirs);

struct Report {
  nlohmann::ordered_json json;  // report.json
  std::string markdown;         // report.md (without the figures section)
  std::vector<std::string> missing;  // outputs a table needed but no seed had
};

Report build_report(const std::vector<std::string>& seed_dirs);

// Table names in report.json["tables"] (the integration test checks them all).
const std::vector<std::string>& table_names();

}  // namespace slgp::app::reproduce
