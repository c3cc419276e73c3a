// Every hostile-but-realistic input of issue 15, run through the real `slgp`:
// each must end with its documented exit code and a message that names the
// problem (README, "Exit codes"), never a crash, a hang, a silent fallback or
// an allocation the machine cannot hold. A case that regresses fails here with
// the command and its output.
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/data/dataset.h"
#include "slgp/render/assets.h"
#include "test_util.h"

namespace slgp {
namespace {

namespace fs = std::filesystem;

using Case = test::CommandCase;
void expect_case(const Case& c) { test::expect_command(c); }

std::string bundled(const std::string& file) { return render::find_asset("models/" + file).parent_path().string(); }

// Sizes past the memory cap are refused before anything is allocated (they
// used to grow to 15-21 GB and end in bad_alloc). --max-memory makes the cap
// the same on every machine.
TEST(BadInput, SizesPastTheMemoryCapAreRefused) {
  test::TempDir dir;
  for (const Case& c : std::vector<Case>{
           {"calibrate --samples 100000000000 --data '" + dir.file("none.bin") + "' --out '" + dir.file("c") +
                "' --max-memory 1G",
            1, "--samples 100000000000 would take about"},
           {"evaluate --episodes 100000000 --methods random --max-steps 1 --max-memory 1G", 1,
            "100000000 episodes of 1 methods would take about"},
           {"collect --transitions 2147483648 --out '" + dir.file("d.bin") + "' --max-memory 1G", 1,
            "--transitions 2147483648 would take about 100.0 GiB"},
           {"plan --set samples=100000 --set horizon=500 --max-memory 1G", 1, "slgp with these parameters"},
           {"dagger --out '" + dir.file("g") + "' --data '" + dir.file("none.bin") +
                "' --steps 1000000000 --max-memory 1G",
            1, "--steps 1000000000 would take"},
           {"collect --transitions 1000 --out '" + dir.file("d.bin") + "' --max-memory lots", 1,
            "--max-memory expects a size such as 512M"},
       }) {
    expect_case(c);
  }
  EXPECT_FALSE(fs::exists(dir.file("d.bin")));
}

// `slgp plan` polls the interrupt inside an iteration: a call that takes ~20 s
// ends with 130 after SIGINT instead of finishing (exit 0).
TEST(BadInput, PlanStopsOnSigint) {
  for (const char* signal : {"INT", "TERM"}) {
    const test::CommandResult r = test::run_slgp_with_shell_prefix(
        std::string("timeout --preserve-status -s ") + signal + " 2",
        "plan --set samples=100000 --set horizon=50 --set iterations=20");
    EXPECT_EQ(r.exit_code, 130) << signal << "\n" << r.output;
    EXPECT_NE(r.output.find("interrupted"), std::string::npos) << r.output;
  }
}

// A kernel set that does not exist (or that this CPU lacks) is refused before any work.
TEST(BadInput, UnknownKernelSetIsRefused) {
  const test::CommandResult r = test::run_slgp_with_shell_prefix("SLGP_KERNELS=avx9000", "plan");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("SLGP_KERNELS=avx9000: unknown kernel set: use generic, avx2 or avx512"), std::string::npos)
      << r.output;
  // Another set gives the same plan, bit for bit.
  const test::CommandResult avx2 = test::run_slgp_with_shell_prefix("SLGP_KERNELS=avx2", "plan --json");
  const test::CommandResult generic = test::run_slgp_with_shell_prefix("SLGP_KERNELS=generic", "plan --json");
  ASSERT_EQ(avx2.exit_code, 0) << avx2.output;
  ASSERT_EQ(generic.exit_code, 0) << generic.output;
  const auto plan_of = [](const std::string& output) {
    nlohmann::json j = nlohmann::json::parse(output);
    return j["best"].dump() + j["first_action"].dump();
  };
  EXPECT_EQ(plan_of(avx2.output), plan_of(generic.output));
}

// τ belongs to the models it was certified with; nothing falls back silently.
TEST(BadInput, ThresholdBoundToItsModels) {
  test::TempDir dir;
  const std::string calib = bundled("calib/threshold.json");
  expect_case({"plan --calib DOES_NOT_EXIST", 1, "the calibration folder DOES_NOT_EXIST does not exist"});
  expect_case({"plan --calib '" + bundled("wm/world_model.ckpt") + "'", 1, "it is a model folder, not a calibration"});
  // The bundled τ with a classifier it was not certified for.
  fs::copy(calib, dir.path() / "calib", fs::copy_options::recursive);
  {
    std::ifstream in(dir.file("calib/threshold.json"));
    nlohmann::json j = nlohmann::json::parse(in);
    j["models"]["classifier"] = "xxh3:0000000000000000";
    std::ofstream(dir.file("calib/threshold.json")) << j.dump(2);
  }
  expect_case({"plan --calib '" + dir.file("calib") + "'", 1, "certified for another classifier"});
  // A file without the models it belongs to (written before version 2) is refused too.
  {
    std::ofstream(dir.file("calib/threshold.json")) << R"({"threshold": 0.5})";
  }
  expect_case({"plan --calib '" + dir.file("calib") + "'", 1, "does not say which models it was certified with"});
  // --uncalibrated plans at the paper's τ and every output says so.
  const test::CommandResult r = test::run_slgp("plan --calib '" + dir.file("calib") + "' --uncalibrated --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_FALSE(j["calibrated"].get<bool>());
  EXPECT_FLOAT_EQ(j["threshold"].get<float>(), 0.407f);
  EXPECT_NE(j["threshold_source"].get<std::string>().find("uncalibrated"), std::string::npos);
  const test::CommandResult human = test::run_slgp("plan --uncalibrated");
  ASSERT_EQ(human.exit_code, 0) << human.output;
  EXPECT_NE(human.output.find("warning: uncalibrated: the paper's τ = 0.407"), std::string::npos) << human.output;
  // And the bundled calibration belongs to the bundled models.
  const test::CommandResult ok = test::run_slgp("plan --json");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_TRUE(nlohmann::json::parse(ok.output)["calibrated"].get<bool>());
}

TEST(BadInput, NonFiniteAndMalformedNumbers) {
  test::TempDir dir;
  for (const Case& c : std::vector<Case>{
           {"collect --action-scale inf --out '" + dir.file("d.bin") + "'", 1, "expects a finite decimal number, got 'inf'"},
           {"collect --action-scale nan --out '" + dir.file("d.bin") + "'", 1, "expects a finite decimal number"},
           {"train-clf --lr nan --data x --wm y --out '" + dir.file("c") + "'", 1, "expects a finite decimal number"},
           {"plan --seed -1", 1, "expects a whole decimal number of at least 0, got '-1'"},
           {"plan --state 0x10,3,0,0", 1, "'0x10' is not a finite number"},
           {"plan --seed 0x10", 1, "expects a whole decimal number"},
           {"samplecomplexity --trials 1e12", 1, "--trials expects whole numbers from 1 to 10,000,000 (got 1000000000000)"},
           {"collect --transitions 0 --out '" + dir.file("d.bin") + "'", 1, "must be at least 1 (got 0)"},
           {"collect --transitions 1.5 --out '" + dir.file("d.bin") + "'", 1, "expects a whole decimal number"},
           {"train-wm --hidden 100000 --data x --out '" + dir.file("wm") + "'", 1, "Value 100000 not in range 1 to 4096"},
           {"train-clf --batch 0 --data x --wm y --out '" + dir.file("c") + "'", 1, "not in range 1 to 65536"},
           {"train-lang --hidden 99999 --out '" + dir.file("l") + "'", 1, "not in range 1 to 4096"},
       }) {
    expect_case(c);
  }
  // The range message is short (it once printed a 309-digit bound).
  EXPECT_LT(test::run_slgp("collect --transitions 0 --out '" + dir.file("d.bin") + "'").output.size(), 300u);
  EXPECT_FALSE(fs::exists(dir.file("d.bin")));
}

TEST(BadInput, PositionsOutsideTheMaze) {
  for (const Case& c : std::vector<Case>{
           {"plan --state 100,100,0,0", 1, "is outside the maze"},
           {"plan --goal -5,-5", 1, "is outside the maze"},
           {"plan --state 9.5,3,5,0", 1, "faster than the top speed"},
           {"plan --state 0.1,3,0,0", 1, "overlaps a wall"},
           {"env step --state 100,100,0,0 --action 0,0", 1, "is outside the maze"},
           {"env step --state 9.5,3,1e30,0 --action 0,0", 1, "faster than the top speed"},
           {"env step --state 9.5,3,2,0 --action 1,0 --json", 0, "\"states\""},
       }) {
    expect_case(c);
  }
}

TEST(BadInput, ListsAndCountsAreNotSilentlyAdjusted) {
  test::TempDir dir;
  fs::create_directories(dir.path() / "script_dir");
  for (const Case& c : std::vector<Case>{
           {"evaluate --methods random,,cem", 1, "--methods has an empty item in 'random,,cem'"},
           {"evaluate --methods random,", 1, "--methods has an empty item"},
           {"safemass --alphas ,,", 1, "--alphas has an empty item"},
           {"evaluate --per-route 0 --methods random", 1, "--per-route must be at least 1 (got 0)"},
           {"evaluate --threads -3 --methods random", 1, "--threads must be at least 0"},
           {"calibrate --threads -3 --data x --out '" + dir.file("c") + "'", 1, "--threads must be at least 0"},
           {"train-wm --threads -3 --data x --out '" + dir.file("w") + "'", 1, "--threads must be at least 0"},
           {"train-clf --threads -3 --data x --wm x --out '" + dir.file("k") + "'", 1, "--threads must be at least 0"},
           {"reproduce --out '" + dir.file("r") + "' --seeds 1,,2", 1, "--seeds has an empty item"},
           {"explore --script '" + dir.file("script_dir") + "'", 1, "is a folder"},
           {"samplecomplexity --p-safe 1e-12 --trials 10 --k 10 --json", 0, "\"rows\""},
       }) {
    expect_case(c);
  }
}

TEST(BadInput, ArgumentErrorsExitOne) {
  for (const Case& c : std::vector<Case>{
           {"plan --no-such-flag", 1, "no-such-flag"},
           {"no-such-command", 1, "no-such-command"},
           {"plan --method", 1, "--method"},
           {"evaluate --episodes", 1, "--episodes"},
       }) {
    expect_case(c);
  }
  EXPECT_EQ(test::run_slgp("--help").exit_code, 0);
  EXPECT_EQ(test::run_slgp("plan --help").exit_code, 0);
  EXPECT_EQ(test::run_slgp("--version").exit_code, 0);
}

TEST(BadInput, MessagesNameTheFile) {
  const std::string wm = bundled("wm/world_model.ckpt");
  const test::CommandResult r = test::run_slgp("explore --lang '" + wm + "' --script /dev/null");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(wm + "/aligner.ckpt"), std::string::npos) << r.output;
}

// A writer killed outright leaves FILE.tmp.PID; the next write to FILE removes it and says so.
TEST(BadInput, StaleTemporaryFilesAreRemoved) {
  test::TempDir dir;
  pid_t gone = 4'000'000;  // above the usual pid_max; skip any that happens to exist
  while (::kill(gone, 0) == 0 || errno != ESRCH) ++gone;
  const std::string stale = dir.file("d.bin.tmp." + std::to_string(gone));
  std::ofstream(stale) << "partial";
  const std::string live = dir.file("d.bin.tmp.1");  // pid 1 is running: not ours to remove
  std::ofstream(live) << "in progress";
  const test::CommandResult r = test::run_slgp("collect --transitions 200 --out '" + dir.file("d.bin") + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_NE(r.output.find("note: removed " + stale), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir.file("d.bin")));
}

TEST(BadInput, NonFiniteDataAreRefused) {
  test::TempDir dir;
  // A dataset whose checksum is valid but whose numbers are not (only a writer
  // bug makes one): the reader refuses it instead of training on NaN.
  const std::string data = dir.file("d.bin");
  ASSERT_EQ(test::run_slgp("collect --transitions 200 --out '" + data + "'").exit_code, 0);
  data::Dataset d = data::load_dataset(data);
  d.next_state[4 * 7 + 2] = std::numeric_limits<float>::quiet_NaN();
  data::save_dataset(data, d);
  expect_case({"data info '" + data + "'", 1, "transition 7 holds a non-finite number (nan)"});
  expect_case({"train-clf --data '" + data + "' --wm '" + bundled("wm/world_model.ckpt") + "' --out '" +
                   dir.file("clf") + "' --epochs 1",
               1, "non-finite number"});
}

// A terminal that cannot position the cursor gets an error, not a one-line mess.
TEST(BadInput, DumbTerminalIsRefused) {
  if (std::system("command -v script > /dev/null 2>&1") != 0) GTEST_SKIP() << "util-linux `script` not installed";
  const test::CommandResult r =
      test::run_shell(std::string("TERM=dumb script -qec \"'") + SLGP_SLGP_EXE + "' explore\" /dev/null");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot position the cursor"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace slgp
