// The reproduction pipeline end to end: `slgp reproduce --quick` into a
// temporary folder produces report.md / report.json with every table and
// every figure as a valid PNG; a re-run resumes (every phase skipped);
// `--emit-jobs` and `slgp report` work on the same folder; bad input fails
// with a message; and the paper's figures, built from made-up results, keep
// their labels apart and inside the image.
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <optional>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include <fmt/format.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "render_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/paper_numbers.h"
#include "test_util.h"

#include "figures.h"  // the paper's figure builders (slgp_reproduce_figures)

namespace slgp {
namespace {

namespace fs = std::filesystem;
using test::run_slgp;

// A PNG worth looking at is more than a few hundred bytes.
constexpr std::uintmax_t kMinimumPngBytes = 2000;

const char* const kTables[] = {"table1_selection_bias",   "table2_methods",      "route_accuracy",
                               "table3_ablations",        "table4_sample_complexity",
                               "table6_cw_tau_sweep",     "world_model_quality"};

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool is_png(const fs::path& path) {
  const std::string bytes = read_file(path);
  return bytes.size() >= 8 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0;
}

// The paper's Figures 2–7 and one maze per route.
constexpr size_t kExpectedFigures = 6 + 9;

// The figure files report.json lists (report.json["figures"], "figures/NAME.png").
std::vector<std::string> listed_figures(const fs::path& report_json) {
  std::vector<std::string> names;
  const nlohmann::json report = nlohmann::json::parse(read_file(report_json));
  for (const auto& f : report["figures"]) {
    names.push_back(fs::path(f.get<std::string>()).filename().string());
  }
  return names;
}

// One quick run, checked as a whole (gtest_discover_tests runs each test in
// its own process, so the checks share one test to run the pipeline once).
TEST(Reproduce, QuickRunProducesEveryTableAndFigureAndResumes) {
  test::TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  const std::string out = " --out '" + dir.string() + "'";
  const auto first = run_slgp("reproduce --quick --seeds 1,2 --threads 2 --dagger" + out);
  const bool figures = first.output.find("could not be rendered") == std::string::npos;
  ASSERT_TRUE(first.exit_code == 0 || !figures) << first.output;

  {
    SCOPED_TRACE("tables");
    ASSERT_TRUE(fs::exists(dir / "report.md")) << first.output;
    ASSERT_TRUE(fs::exists(dir / "report.json"));
    const auto report = nlohmann::json::parse(read_file(dir / "report.json"));
    EXPECT_EQ(report["profile"]["name"], "quick");
    EXPECT_EQ(report["seeds"].size(), 2u);
    for (const char* table : kTables) {
      ASSERT_TRUE(report["tables"].contains(table)) << table;
      EXPECT_FALSE(report["tables"][table]["rows"].empty()) << table;
    }
    EXPECT_TRUE(report["missing"].empty()) << report["missing"].dump();
    for (const auto& row : report["tables"]["table2_methods"]["rows"]) {
      ASSERT_TRUE(row["success_rate"]["ours"].is_object()) << row.dump();
      EXPECT_EQ(row["success_rate"]["ours"]["n"], 2) << row["method"];
      // The privileged reference is not in the paper; every other row has the paper's number.
      const bool floor = row["method"].get<std::string>().starts_with("reference");
      EXPECT_EQ(row["success_rate"]["paper"].is_number(), !floor) << row["method"];
    }
    // Both objectives, and the floor, in Table 2 and in Table 1.
    std::set<std::string> methods;
    for (const auto& row : report["tables"]["table2_methods"]["rows"]) methods.insert(row["method"]);
    for (const char* m : {"slgp", "slgp_paper", "slgp_lang", "slgp_lang_paper", "reference", "reference_lang"}) {
      EXPECT_TRUE(methods.count(m)) << m;
    }
    ASSERT_TRUE(report["tables"].contains("table1_paper_objective"));
    EXPECT_EQ(report["tables"]["table1_paper_objective"]["method"], "slgp_paper");
    EXPECT_FALSE(report["tables"]["table1_paper_objective"]["rows"].empty());
    // Table 3 ends with the Figure 3 run under the exact mixture (measured, both seeds).
    const auto& table3 = report["tables"]["table3_ablations"]["rows"];
    ASSERT_FALSE(table3.empty());
    EXPECT_EQ(table3.back()["group"], "alpha_exact_mixture") << table3.back().dump();
    EXPECT_EQ(table3.back()["min_safe_mass"]["ours"]["n"], 2) << table3.back().dump();
    // Table 4 is `slgp samplecomplexity` at the profile's trial count, per seed.
    for (const auto& row : report["tables"]["table4_sample_complexity"]["rows"]) {
      EXPECT_EQ(row["eq9_printed"]["n"], 2) << row.dump();
      EXPECT_TRUE(row["empirical_mean"]["ours"]["mean"].is_number()) << row.dump();
    }
    // The FSR ratio random / planner is undefined, never 0, where the planner's FSR is 0.
    for (const auto& [table, calib] : {std::pair{"table1_selection_bias", "calib/report.json"},
                                       std::pair{"table1_paper_objective", "calib/paper/report.json"}}) {
      for (const auto& row : report["tables"][table]["rows"]) {
        const std::string quantity = row["quantity"];
        if (!quantity.starts_with("FSR ratio")) continue;
        const char* level = quantity.find("τ*") != std::string::npos ? "/table_1" : "/at_paper_threshold";
        int zero = 0;
        for (const char* seed : {"seed-1", "seed-2"}) {
          const auto c = nlohmann::json::parse(read_file(dir / seed / calib));
          zero += c[nlohmann::json::json_pointer(std::string(level) + "/planner_holdout/false_safe_rate")] == 0.0;
        }
        SCOPED_TRACE(std::string(table) + ": " + quantity);
        if (zero == 2) {
          EXPECT_TRUE(row["ours"].is_null()) << row.dump();
          EXPECT_TRUE(row["note"].get<std::string>().starts_with("undefined")) << row.dump();
        } else {
          ASSERT_TRUE(row["ours"].is_object()) << row.dump();
          EXPECT_EQ(row["ours"]["n"], 2 - zero) << row.dump();
          EXPECT_GT(row["ours"]["mean"].get<double>(), 0.0) << row.dump();
        }
      }
    }
    const auto seed_profile = nlohmann::json::parse(read_file(dir / "seed-1" / "profile.json"));
    const auto command = run_slgp(
        fmt::format("samplecomplexity --seed 1 --json --trials {}", seed_profile["samplecomplexity_trials"].get<int>()));
    ASSERT_EQ(command.exit_code, 0) << command.output;
    EXPECT_EQ(nlohmann::json::parse(command.output),
              nlohmann::json::parse(read_file(dir / "seed-1" / "eval" / "samplecomplexity.json")));
    const std::string md = read_file(dir / "report.md");
    ASSERT_TRUE(report["tables"].contains("dagger"));
    EXPECT_FALSE(report["tables"]["dagger"]["rows"].empty());
    for (const char* heading : {"## Table 1", "## Table 2", "## Route accuracy", "## Table 3", "## Table 4",
                                "## Table 6", "## World-model quality", "## DAgger refinement"}) {
      EXPECT_NE(md.find(heading), std::string::npos) << heading;
    }
    EXPECT_NE(md.find("where and why ours differs"), std::string::npos);
    for (const char* seed : {"seed-1", "seed-2"}) {
      for (const char* file : {"dataset.bin", "wm/world_model.ckpt", "wm/world_model_dropout.ckpt",
                               "clf/safety_classifier.ckpt", "lang/aligner.ckpt", "calib/report.json",
                               "eval/table2.json", "eval/routes.json", "eval/safemass.json",
                               "dagger/report.json", "dagger/round-1/dataset.bin",
                               "dagger/round-1/clf/safety_classifier.ckpt", "dagger/calib/report.json", "calib/paper/report.json"}) {
        EXPECT_TRUE(fs::exists(dir / seed / file)) << seed << "/" << file;
      }
    }
  }
  if (figures) {
    SCOPED_TRACE("figures");
    const std::vector<std::string> names = listed_figures(dir / "report.json");
    EXPECT_EQ(names.size(), kExpectedFigures);
    EXPECT_NE(std::find(names.begin(), names.end(), "fig2_fsr.png"), names.end());
    for (const std::string& name : names) {
      for (const fs::path& folder : {dir / "figures", dir / "seed-1" / "figures"}) {
        const fs::path path = folder / name;
        ASSERT_TRUE(fs::exists(path)) << path;
        EXPECT_TRUE(is_png(path)) << path;
        EXPECT_GT(fs::file_size(path), kMinimumPngBytes) << path;
      }
    }
  } else {
    std::cout << "[  NOTE    ] no EGL display here, figures not checked: " << first.output << "\n";
  }
  {
    SCOPED_TRACE("resume");
    const auto again = run_slgp("reproduce --quick --seeds 1,2 --threads 2 --no-figures --dagger" + out);
    ASSERT_EQ(again.exit_code, 0) << again.output;
    EXPECT_NE(again.output.find("0 run, 26 skipped"), std::string::npos) << again.output;
    EXPECT_NE(again.output.find("skipped: already done"), std::string::npos);
    // One seed of a folder that holds two (seeds run as separate processes): the hint to merge.
    const auto one = run_slgp("reproduce --quick --seeds 2 --threads 2 --no-figures --dagger" + out);
    ASSERT_EQ(one.exit_code, 0) << one.output;
    EXPECT_NE(one.output.find("holds 2 seed folders and this report covers 1"), std::string::npos) << one.output;
  }
  {
    SCOPED_TRACE("slgp report");
    const fs::path merged = dir / "merged";
    const auto r = run_slgp("report --no-figures '" + (dir / "seed-1").string() + "' '" + (dir / "seed-2").string() +
                            "' --out '" + merged.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(nlohmann::json::parse(read_file(merged / "report.json"))["seeds"].size(), 2u);
  }
  {
    SCOPED_TRACE("--emit-jobs");
    const auto r = run_slgp("reproduce --quick --seeds 1,2 --emit-jobs" + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string models = read_file(dir / "jobs" / "stage1_models.txt");
    const std::string evaluation = read_file(dir / "jobs" / "stage2_evaluate.txt");
    EXPECT_NE(models.find("--seeds 1 --only collect"), std::string::npos) << models;
    EXPECT_NE(models.find("--seeds 2 --only collect"), std::string::npos) << models;
    EXPECT_NE(evaluation.find("--only ablations --cells "), std::string::npos) << evaluation;
    // The paper objective's τ exists before any evaluation reads it.
    EXPECT_NE(models.find("--seeds 2 --only collect,wm,wm_dropout,clf,lang,calibrate,calibrate_paper"),
              std::string::npos) << models;
    EXPECT_NE(read_file(dir / "jobs" / "stage3_report.txt").find(" report "), std::string::npos);
    // A stage-2 job on finished outputs is a no-op that says so.
    const auto job = run_slgp("reproduce --quick --seeds 1 --only safemass" + out);
    EXPECT_EQ(job.exit_code, 0) << job.output;
    EXPECT_NE(job.output.find("skipped"), std::string::npos);
  }
}

// ---------------------------------------------------------------------------
// The paper's figures, built from a made-up report.json and seed outputs: no
// two labels overlap and none leaves the image, also where the methods crowd.

using ordered_json = nlohmann::ordered_json;

ordered_json stat_json(double mean, double std = 0) { return {{"mean", mean}, {"std", std}, {"n", 2}}; }

// How the made-up results lie.
enum class Results {
  kLikeThePaper,  // ours a hair off the paper's numbers: every "(paper)" point on its method's
  kSpread,        // ours apart from the paper's
  kExtremes,      // ours at 0% and 100%, on the plots' corners
};

// Ours for Table 2 (success, wall contact, route accuracy), from the paper's row.
std::array<double, 3> ours_for(const paper::Table2Row& row, size_t index, Results results) {
  const double success = row.success.value_or(0.7), wall = row.wall.value_or(0.12), route = row.route.value_or(0.5);
  switch (results) {
    case Results::kLikeThePaper: return {success - 0.001, wall + 0.001, route};
    case Results::kSpread: return {0.3 + 0.07 * static_cast<double>(index), 0.4 - 0.035 * static_cast<double>(index),
                                   1.0 / (1.0 + static_cast<double>(index))};
    case Results::kExtremes: return {index % 2 ? 1.0 : 0.0, index % 3 ? 0.0 : 1.0, index % 2 ? 1.0 : 0.0};
  }
  return {};
}

ordered_json made_up_report(Results results) {
  ordered_json report;
  report["profile"] = {{"name", "quick"}};
  ordered_json& table1 = report["tables"]["table1_selection_bias"]["rows"];
  for (int k = 0; k < 8; ++k) {
    const double fsr = results == Results::kExtremes ? (k % 2 ? 1.0 : 0.0) : 0.049 + 0.01 * k;
    table1.push_back({{"ours", stat_json(fsr, 0.004)}});
  }
  ordered_json& table2 = report["tables"]["table2_methods"]["rows"];
  size_t index = 0;
  for (const paper::Table2Row& row : paper::kTable2) {
    const auto [success, wall, route] = ours_for(row, index++, results);
    auto paper_value = [](std::optional<double> v) { return v ? ordered_json(*v) : ordered_json(nullptr); };
    table2.push_back({{"method", row.method},
                      {"success_rate", {{"ours", stat_json(success, 0.05)}, {"paper", paper_value(row.success)}}},
                      {"wall_contact", {{"ours", stat_json(wall, 0.01)}, {"paper", paper_value(row.wall)}}},
                      {"route_accuracy", {{"ours", stat_json(route, 0.02)}, {"paper", paper_value(row.route)}}}});
  }
  return report;
}

// Figure 3's runs: safe mass per iteration for each curve, the bound a hair above the paper's.
ordered_json made_up_safemass(Results results) {
  ordered_json runs = ordered_json::array();
  const std::vector<std::pair<double, std::string>> kinds = {
      {0.0, "none"}, {0.2, "moment_matching"}, {0.2, "exact_mixture"}};
  for (size_t k = 0; k < kinds.size(); ++k) {
    std::vector<double> mass;
    for (int t = 0; t < 50; ++t) {
      mass.push_back(results == Results::kExtremes ? (k == 0 ? 1.0 : 0.0)
                                                   : 0.06 + 0.9 * std::exp(-0.2 * t * (k + 1)) * (k == 0 ? 0 : 1));
    }
    runs.push_back({{"alpha", kinds[k].first}, {"update", kinds[k].second}, {"safe_mass", mass}, {"bound", 0.0612}});
  }
  return {{"runs", runs}};
}

// Route episodes: a confusion matrix per method (mostly right, a few slips and
// unfinished episodes), and slgp_lang's paths with long instructions.
ordered_json made_up_routes(const maze::Maze& maze) {
  const int routes = maze.route_count();
  ordered_json methods = ordered_json::array();
  for (const char* method : {"cem", "slgp", "slgp_lang"}) {
    ordered_json counts = ordered_json::array();
    for (int i = 0; i < routes; ++i) {
      std::vector<int> row(static_cast<size_t>(routes) + 1, 0);
      row[static_cast<size_t>(i)] = 128;
      row[static_cast<size_t>((i + 1) % routes)] = 3;
      row.back() = 11;
      counts.push_back(row);
    }
    methods.push_back({{"method", method}, {"confusion", {{"counts", counts}}}, {"results", ordered_json::array()}});
  }
  ordered_json specs = ordered_json::array();
  for (int i = 0; i < routes; ++i) {
    const float x = static_cast<float>(maze.width()) - 0.5f, y = static_cast<float>(maze.height()) - 0.5f;
    specs.push_back({{"start", {0.5, 0.5}}, {"goal", {x, y}}, {"instructed_route", i},
                     {"instruction", "go through the " + maze.route_colors_text(i, " door, then the ") +
                                         " door and on to the goal in the far corner"}});
    methods.back()["results"].push_back(
        {{"instructed_route", i}, {"route", i % 2 ? i : -1}, {"path", {{0.5, 0.5}, {x / 2, y / 2}, {x, y}}}});
  }
  return {{"methods", methods}, {"episode_specs", specs}};
}

app::reproduce::FigureInputs made_up_inputs(const maze::Maze& maze, Results results) {
  app::reproduce::FigureInputs in;
  in.report = made_up_report(results);
  in.profile = app::reproduce::profile_named("quick");
  in.maze = maze;
  in.seed_name = "seed-1";
  in.style = render::resolved({.font = test::shared_font()});
  for (int seed = 0; seed < 2; ++seed) {
    in.safemass.push_back(made_up_safemass(results));
    in.routes.push_back(made_up_routes(maze));
    std::map<std::string, ordered_json>& cells = in.ablations.emplace_back();
    int k = 0;
    for (const app::reproduce::AblationCell& cell : in.profile.figure7_cells()) {
      if (k++ == 4) continue;  // a cell not run yet
      const double accuracy = results == Results::kExtremes ? k % 2 : 0.111 * k;
      cells[cell.key()] = {{"methods", {{{"method", app::reproduce::kAblationMethod},
                                         {"route_accuracy", accuracy},
                                         {"wall_contact", {{"mean", 1 - accuracy}}}}}}};
    }
  }
  return in;
}

TEST(ReproduceFigures, EveryPaperFigureKeepsItsLabelsApartAndInside) {
  for (const std::string& map : {std::string("colordoor"), std::string("three-walls")}) {
    const maze::Maze maze = test::bundled_map(map);
    for (const Results results : {Results::kLikeThePaper, Results::kSpread, Results::kExtremes}) {
      const std::vector<app::reproduce::FigureScene> figures = app::reproduce::build_figures(made_up_inputs(maze, results));
      ASSERT_EQ(figures.size(), app::reproduce::figure_files(maze).size());
      for (const app::reproduce::FigureScene& figure : figures) {
        SCOPED_TRACE(fmt::format("{}, results {}: {}", map, static_cast<int>(results), figure.file));
        test::expect_text_layout_clean(figure.scene);
      }
    }
  }
}

TEST(ReproduceErrors, BadInputFailsWithAMessage) {
  test::TempDir dir;
  const std::string out = " --out '" + dir.file("run") + "'";
  test::expect_commands({{"reproduce --quick --seeds 1,x" + out, 1, "--seeds"},
                         {"reproduce --quick --only teleport" + out, 1, "unknown phase"},
                         {"reproduce --profile huge" + out, 1, "unknown profile"},
                         {"report '" + dir.path().string() + "'", 1, "no seed folders"},
                         {"reproduce --quick --cells x" + out, 1, ""},
                         {"reproduce --quick --route-methods slgp_lang,teleport" + out, 1, "unknown method 'teleport'"},
                         {"reproduce --quick --table2-methods slgp,slgp" + out, 1, "lists slgp twice"},
                         {"reproduce --quick --route-methods ," + out, 1, "empty item"}});
}

// --route-methods / --table2-methods: the lists go into the seed's profile.json,
// a resume with other lists is refused, the emitted jobs pass them on, and the
// report's route table has the run's methods, not the profile's eight.
TEST(ReproduceMethods, ChosenListsAreRecordedKeptAndReported) {
  test::TempDir dir;
  const std::string out = " --out '" + dir.file("run") + "'";
  const std::string lists = " --route-methods slgp_lang,reference_lang --table2-methods slgp";
  const auto first = run_slgp("reproduce --quick --seeds 1 --only collect" + lists + out);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const fs::path seed = fs::path(dir.file("run")) / "seed-1";
  const nlohmann::json profile = nlohmann::json::parse(read_file(seed / "profile.json"));
  EXPECT_EQ(profile["route_methods"], nlohmann::json::array({"slgp_lang", "reference_lang"}));
  EXPECT_EQ(profile["table2_methods"], nlohmann::json::array({"slgp"}));

  const auto other = run_slgp("reproduce --quick --seeds 1 --only collect --table2-methods slgp --route-methods slgp_lang" + out);
  EXPECT_EQ(other.exit_code, 1) << other.output;
  EXPECT_NE(other.output.find("was started with route_methods"), std::string::npos) << other.output;
  const auto defaults = run_slgp("reproduce --quick --seeds 1 --only collect" + out);
  EXPECT_EQ(defaults.exit_code, 1) << defaults.output;

  const auto jobs = run_slgp("reproduce --quick --seeds 1 --emit-jobs" + lists + out);
  ASSERT_EQ(jobs.exit_code, 0) << jobs.output;
  const std::string models = read_file(fs::path(dir.file("run")) / "jobs" / "stage1_models.txt");
  EXPECT_NE(models.find("--table2-methods slgp --route-methods slgp_lang,reference_lang"), std::string::npos)
      << models;

  // The routes phase's output for the chosen methods (a stand-in: the report only reads it).
  fs::create_directories(seed / "eval");
  std::ofstream(seed / "eval" / "routes.json")
      << R"({"methods": [{"method": "slgp_lang", "route_accuracy": 1.0, "success_rate": 1.0, "wall_contact": {"mean": 0.0}},
                         {"method": "reference_lang", "route_accuracy": 0.5, "success_rate": 1.0, "wall_contact": {"mean": 0.0}}]})";
  const auto report = run_slgp("report --no-figures '" + dir.file("run") + "'");
  ASSERT_TRUE(fs::exists(fs::path(dir.file("run")) / "report.json")) << report.output;
  const nlohmann::json json = nlohmann::json::parse(read_file(fs::path(dir.file("run")) / "report.json"));
  std::vector<std::string> methods;
  for (const auto& row : json["tables"]["route_accuracy"]["rows"]) methods.push_back(row["method"]);
  EXPECT_EQ(methods, (std::vector<std::string>{"slgp_lang", "reference_lang"}));
  EXPECT_DOUBLE_EQ(json["tables"]["route_accuracy"]["rows"][1]["route_accuracy"]["mean"].get<double>(), 0.5);
}

}  // namespace
}  // namespace slgp
