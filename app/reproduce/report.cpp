// Builds report.md and report.json from the seed folders. Each number is the
// mean ± std over the seeds that have it (std with n − 1; a single seed
// shows its value), next to the paper's figure and a note. The tables
// themselves are in report_tables.cpp, their building blocks in report_data.h.
#include "report.h"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "profile.h"
#include "report_data.h"
#include "report_tables.h"
#include "slgp/engine/error.h"

namespace slgp::app::reproduce {
namespace {

namespace fs = std::filesystem;

std::vector<SeedData> load_seeds(const std::vector<std::string>& seed_dirs) {
  std::vector<SeedData> seeds;
  for (const std::string& d : seed_dirs) seeds.push_back(load_seed(d));
  const std::string profile_name = seeds.front().profile.value("name", "full");
  for (const SeedData& s : seeds) {
    if (s.profile.value("name", "full") != profile_name) {
      throw Error(fmt::format("{} was made with the {} profile and {} with the {} profile: merge folders of one "
                              "profile only",
                              seeds.front().dir, profile_name, s.dir, s.profile.value("name", "?")));
    }
  }
  return seeds;
}

// The profile with the method lists the run chose (reproduce --table2-methods,
// --route-methods; recorded in each seed's profile.json). A folder from before
// the lists were recorded, or a malformed list, keeps the profile's own.
Profile with_recorded_methods(Profile profile, const ordered_json& recorded) {
  auto take = [&](const char* key, std::vector<std::string>& list) {
    if (!recorded.is_object() || !recorded.contains(key) || !recorded[key].is_array()) return;
    std::vector<std::string> methods;
    for (const ordered_json& m : recorded[key]) {
      if (!m.is_string()) return;
      methods.push_back(m.get<std::string>());
    }
    list = methods;
  };
  take("table2_methods", profile.table2_methods);
  take("route_methods", profile.route_methods);
  return profile;
}

// The outputs every report needs, "DIR: FILE" for each seed that lacks one.
std::vector<std::string> missing_outputs(const std::vector<SeedData>& seeds) {
  const std::pair<const char*, ordered_json SeedData::*> required[] = {
      {"calib/report.json", &SeedData::calib},         {"eval/table2.json", &SeedData::table2},
      {"eval/routes.json", &SeedData::routes},         {"eval/safemass.json", &SeedData::safemass},
      {"eval/samplecomplexity.json", &SeedData::samplecomplexity}, {"wm/metrics.json", &SeedData::wm}};
  std::vector<std::string> missing;
  for (const auto& [file, member] : required) {
    for (const SeedData& s : seeds) {
      if ((s.*member).is_null()) missing.push_back(fmt::format("{}: {}", s.dir, file));
    }
  }
  return missing;
}

std::string report_head(const std::vector<SeedData>& seeds, const std::string& profile_name,
                        const std::vector<std::string>& missing) {
  const size_t n = seeds.size();
  std::string head = fmt::format("# SLGP reproduction report\n\nProfile **{}**, {} seed{}: ", profile_name, n,
                                 n == 1 ? "" : "s");
  std::vector<std::string> seed_names;
  for (const SeedData& s : seeds) seed_names.push_back(fs::path(s.dir).filename().string());
  head += fmt::format("{}.\n\n", fmt::join(seed_names, ", "));
  head += "Every number is ours as mean ± std over the seeds (a single seed shows its value), next to the "
          "paper's single-seed figure. The paper's numbers are from its Tables 1–6 and Appendix E; where ours "
          "differs the last column says where and, as far as we know, why (docs/RESULTS.md has the analysis).\n\n";
  if (profile_name == "quick") {
    head += "> **Quick profile**: 30,000 transitions, a few epochs, short episodes with small planners. It checks "
            "that every phase, table and figure is produced; its numbers are not comparable with the paper.\n\n";
  }
  if (!missing.empty()) {
    head += "Missing outputs (the tables show — for them):\n\n";
    for (const auto& m : missing) head += "- " + m + "\n";
    head += "\n";
  }
  return head;
}

}  // namespace

const std::vector<std::string>& table_names() {
  static const std::vector<std::string> kNames = {"table1_selection_bias", "table2_methods",  "route_accuracy",
                                                  "table3_ablations",      "table4_sample_complexity",
                                                  "table6_cw_tau_sweep",   "world_model_quality"};
  return kNames;
}

std::vector<std::string> find_seed_folders(const std::vector<std::string>& dirs) {
  std::vector<std::string> found;
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw Error(fmt::format("{} is not a folder", dir));
    if (fs::exists(fs::path(dir) / "profile.json")) {
      found.push_back(dir);
      continue;
    }
    std::vector<std::string> here;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && name.rfind("seed-", 0) == 0 && fs::exists(entry.path() / "profile.json"))
        here.push_back(entry.path().string());
    }
    std::sort(here.begin(), here.end());
    found.insert(found.end(), here.begin(), here.end());
  }
  if (found.empty()) {
    throw Error("no seed folders found (DIR/seed-S/profile.json): run `slgp reproduce --out DIR` first");
  }
  return found;
}

Report build_report(const std::vector<std::string>& seed_dirs) {
  const std::vector<SeedData> seeds = load_seeds(seed_dirs);
  const std::string profile_name = seeds.front().profile.value("name", "full");
  const Profile profile = with_recorded_methods(profile_named(profile_name), seeds.front().profile);
  const ReportContext context{seeds, profile, profile_name == "quick"};

  Report report;
  report.missing = missing_outputs(seeds);
  ordered_json tables = ordered_json::object();
  std::string md;
  for (Section& section : report_tables(context)) {
    tables[section.key] = std::move(section.data);
    md += section.markdown;
  }
  Section timing = timing_section(context);
  md += timing.markdown;

  // Figure 3 data (for the report reader).
  ordered_json safemass = ordered_json::array();
  for (const SeedData& s : seeds) {
    if (!s.safemass.is_null()) safemass.push_back(s.safemass);
  }
  report.markdown = report_head(seeds, profile_name, report.missing) + md;
  report.json = {{"profile", profile.to_json()},
                 {"seeds", seed_dirs},
                 {"missing", report.missing},
                 {"tables", tables},
                 {"timing", timing.data},
                 {"figure3_safe_mass", safemass}};
  return report;
}

}  // namespace slgp::app::reproduce
