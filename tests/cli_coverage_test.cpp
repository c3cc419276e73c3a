// Commands and paths that were only exercised by hand before issue 15:
// `train-lang` and `match` on its aligner, `evaluate --per-route`, training and
// the pipeline interrupted by SIGINT and resumed, and the explorer's
// successful exports, `status` and `show`. Each test checks values, not keys.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace slgp {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test::run_slgp;

std::string quoted(const std::string& path) { return "'" + path + "'"; }

TEST(CliCoverage, TrainLangThenMatchOnItsAligner) {
  test::TempDir dir;
  const auto train = run_slgp("train-lang --out " + quoted(dir.file("lang")) + " --epochs 20 --json");
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const json t = json::parse(train.output);
  ASSERT_TRUE(fs::exists(dir.file("lang/aligner.ckpt")));
  for (const auto& set : t["metrics"]) {
    if (set["set"] == "train") {
      EXPECT_GE(set["accuracy"].get<double>(), 0.95) << set.dump();
    }
    if (set["set"] == "negatives") {
      EXPECT_EQ(set["rejected"], set["instructions"]) << "every negative is rejected";
    }
  }
  // The aligner it wrote matches an instruction to its route (6: red then green)
  // and rejects one without a door with the documented exit code 3.
  const auto match = run_slgp("match \"go through the red door then the green door\" --lang " +
                              quoted(dir.file("lang")) + " --json");
  ASSERT_EQ(match.exit_code, 0) << match.output;
  const json m = json::parse(match.output);
  EXPECT_TRUE(m["accepted"].get<bool>());
  EXPECT_EQ(m["routes"], json::array({6}));
  const auto rejected = run_slgp("match \"fly to the moon\" --lang " + quoted(dir.file("lang")));
  EXPECT_EQ(rejected.exit_code, 3) << rejected.output;
  EXPECT_NE(rejected.output.find("rejected (no_door)"), std::string::npos) << rejected.output;
}

TEST(CliCoverage, EvaluatePerRouteFollowsTheInstructions) {
  const auto r = run_slgp(
      "evaluate --methods slgp_lang,random --per-route 1 --max-steps 40 --seed 5 --set samples=40 --set elites=4 "
      "--set iterations=2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  EXPECT_EQ(j["episodes"], 9);
  EXPECT_EQ(j["instructions"].size(), 9u);
  for (const auto& method : j["methods"]) {
    ASSERT_EQ(method["results"].size(), 9u);
    // One episode per instructed route: each row of the confusion matrix (9
    // routes taken, then "none") counts exactly one episode.
    ASSERT_EQ(method["confusion"]["counts"].size(), 9u);
    for (const auto& row : method["confusion"]["counts"]) {
      int total = 0;
      for (const auto& c : row) total += c.get<int>();
      EXPECT_EQ(total, 1) << method["confusion"].dump();
    }
  }
  // slgp_lang is told the route: each episode carries its instructed route.
  for (const auto& e : j["methods"][0]["results"]) EXPECT_GE(e["instructed_route"].get<int>(), 0) << e.dump();
}

TEST(CliCoverage, InterruptedTrainingResumesWhereItStopped) {
  test::TempDir dir;
  const std::string run = quoted(dir.path().string());
  ASSERT_EQ(run_slgp("collect --transitions 20000 --seed 3 --run " + run).exit_code, 0);
  const auto stopped =
      test::run_slgp_with_shell_prefix("timeout --preserve-status -s INT 4", "train-clf --run " + run + " --wm " +
                                           quoted(dir.file("none")) + " --epochs 1");
  EXPECT_EQ(stopped.exit_code, 1) << "no world model: an error, not an interrupt\n" << stopped.output;
  ASSERT_EQ(run_slgp("train-wm --run " + run + " --epochs 1 --decoder-epochs 1").exit_code, 0);
  const auto interrupted =
      test::run_slgp_with_shell_prefix("timeout --preserve-status -s INT 4", "train-clf --run " + run +
                                                                                " --epochs 100000 --patience 100000");
  // (--patience: early stopping must not end it before the interrupt.)
  ASSERT_EQ(interrupted.exit_code, 130) << interrupted.output;
  // The message says what was kept and how to continue.
  const bool resumable = fs::exists(dir.path() / "clf/safety_classifier_training.ckpt");
  EXPECT_NE(interrupted.output.find(resumable ? "--resume`" : "start again with"), std::string::npos)
      << interrupted.output;
  if (!resumable) GTEST_SKIP() << "no epoch finished within 4 s on this machine";
  const auto state = run_slgp("train-clf --run " + run + " --epochs 100000 --resume --json --patience 1");
  ASSERT_EQ(state.exit_code, 0) << state.output;
  const json c = json::parse(state.output);
  EXPECT_GE(c["classifier"]["history"]["epochs"].get<int>(), 2);
  // The calibration note: there is none in this run, so no note.
  EXPECT_EQ(state.output.find("no longer applies"), std::string::npos);
}

TEST(CliCoverage, InterruptedPipelineKeepsFinishedPhasesAndResumes) {
  test::TempDir dir;
  const std::string out = quoted(dir.file("r"));
  // SIGINT once the world model's phase is done (not after a fixed time, which
  // a loaded machine may spend before the first phase ends).
  const std::string marker = dir.file("r/seed-1/phases/wm.json");
  const auto interrupted = test::run_shell(
      "{ '" + std::string(SLGP_SLGP_EXE) + "' reproduce --quick --seeds 1 --out " + out +
      " 2>&1 & pid=$!; for i in $(seq 1200); do [ -e '" + marker + "' ] && break; sleep 0.1; done; kill -INT $pid; "
      "wait $pid; }");
  // (--patience: early stopping must not end it before the interrupt.)
  ASSERT_EQ(interrupted.exit_code, 130) << interrupted.output;
  EXPECT_NE(interrupted.output.find("interrupted"), std::string::npos) << interrupted.output;
  const auto resumed = run_slgp("reproduce --quick --seeds 1 --out " + out);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("skipped: already done"), std::string::npos) << "finished phases are not redone\n"
                                                                     << resumed.output;
  EXPECT_TRUE(fs::exists(dir.file("r/report.md")));
}

TEST(CliCoverage, ExplorerExportsStatusAndShow) {
  test::TempDir dir;
  const std::string script = dir.file("script.txt");
  std::ofstream(script) << "go through the red door then the green door\nstep\nexport maze " << dir.file("m.png")
                        << "\nexport rollouts " << dir.file("r.png") << "\nstatus\nshow params\nshow steps\n";
  const auto r = run_slgp("explore --script " + quoted(script));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"m.png", "r.png"}) {
    std::ifstream png(dir.file(name), std::ios::binary);
    char magic[8] = {};
    png.read(magic, 8);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << name;
    EXPECT_NE(r.output.find("wrote " + dir.file(name)), std::string::npos) << r.output;
  }
  EXPECT_NE(r.output.find("method slgp_lang"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("iter 1/5"), std::string::npos) << "status after one step\n" << r.output;
  EXPECT_NE(r.output.find("route_cost             true"), std::string::npos) << "show params\n" << r.output;
}

}  // namespace
}  // namespace slgp
