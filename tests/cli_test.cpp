// The `slgp` program end to end: env, env step, collect and data info, and the
// errors bad input gives. Runs the real binary.
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace slgp {
namespace {

using nlohmann::json;
using test::run_slgp;

TEST(Cli, HelpListsTheCommands) {
  const auto r = run_slgp("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* command : {"env", "collect", "data"}) EXPECT_NE(r.output.find(command), std::string::npos);
}

TEST(Cli, EnvPrintsTheMapWithDoorLetters) {
  const auto r = run_slgp("env");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("####GGGGGG######BBBBBB######RRRRRR####"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("####RRRRRR######GGGGGG######BBBBBB####"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("\x1b["), std::string::npos) << "no colours when stdout is not a terminal";
}

TEST(Cli, EnvJsonGeometry) {
  const auto r = run_slgp("env --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  EXPECT_EQ(j["grid_size"], 19);
  EXPECT_EQ(j["cells"].size(), 19u * 19u);
  ASSERT_EQ(j["doors"].size(), 6u);
  EXPECT_EQ(j["doors"][0]["color"], "green");
  EXPECT_EQ(j["doors"][3]["color"], "red");
  EXPECT_EQ(j["doors"][3]["wall"], "B");
  EXPECT_EQ(j["routes"].size(), 9u);
  EXPECT_EQ(j["routes"][5]["door_a"], "blue");
  EXPECT_EQ(j["routes"][5]["door_b"], "red");
  EXPECT_FLOAT_EQ(j["dynamics"]["top_speed"].get<float>(), 2.0f);
}

TEST(Cli, EnvStepRepeats) {
  const auto r = run_slgp("env step --state 9.5,1.5,0,-1 --action 0,-1 --repeat 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const json j = json::parse(r.output);
  ASSERT_EQ(j["states"].size(), 5u);
  bool collided = false;
  for (size_t k = 1; k < 5; ++k) {
    collided = collided || j["states"][k]["collision"].get<bool>();
    EXPECT_FALSE(j["states"][k]["safe"].get<bool>());
  }
  EXPECT_TRUE(collided);
  EXPECT_GE(j["states"][4]["y"].get<float>(), 1.2f);
}

TEST(Cli, EnvStepRejectsBadInput) {
  for (const char* args : {"env step --state 1,2 --action 0,0", "env step --state a,b,c,d --action 0,0",
                           "env step --state 0.1,3,0,0 --action 0,0", "env step --state 9,3,0,0 --action 0,nan",
                           "env step --state 9,3,0,0 --action 0,0 --repeat 0"}) {
    const auto r = run_slgp(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.output;
    EXPECT_NE(r.output.find("error"), std::string::npos) << args << ": " << r.output;
  }
}

TEST(Cli, CollectThenDataInfo) {
  test::TempDir dir;
  const std::string file = dir.file("d.bin");
  const auto c = run_slgp("collect --transitions 20000 --seed 3 --out '" + file + "'");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const auto info = run_slgp("data info '" + file + "' --json");
  ASSERT_EQ(info.exit_code, 0) << info.output;
  const json j = json::parse(info.output);
  EXPECT_EQ(j["transitions"], 20000);
  EXPECT_EQ(j["train_transitions"].get<int>() + j["validation_transitions"].get<int>(), 20000);
  EXPECT_EQ(j["regions"].size(), 5u);
  EXPECT_EQ(j["doors"].size(), 6u);
  EXPECT_EQ(j["collection"]["seed"], 3);
  const auto human = run_slgp("data info '" + file + "'");
  EXPECT_EQ(human.exit_code, 0);
  EXPECT_NE(human.output.find("middle room"), std::string::npos);
}

TEST(Cli, CollectIntoRunFolder) {
  test::TempDir dir;
  const auto c = run_slgp("collect --transitions 1000 --run '" + dir.path().string() + "'");
  ASSERT_EQ(c.exit_code, 0) << c.output;
  const auto info = run_slgp("data info --run '" + dir.path().string() + "' --json");
  ASSERT_EQ(info.exit_code, 0) << info.output;
  EXPECT_EQ(json::parse(info.output)["transitions"], 1000);
}

TEST(Cli, DataInfoOnADamagedFileIsAClearError) {
  test::TempDir dir;
  const std::string file = dir.file("bad.bin");
  std::ofstream(file) << "definitely not a dataset";
  const auto r = run_slgp("data info '" + file + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("not an SLGP dataset"), std::string::npos) << r.output;
  const auto missing = run_slgp("data info '" + dir.file("missing.bin") + "'");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("does not exist"), std::string::npos) << missing.output;
}

TEST(Cli, CollectRejectsBadNumbers) {
  test::TempDir dir;
  const auto r = run_slgp("collect --transitions -5 --out '" + dir.file("x.bin") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  const auto corr = run_slgp("collect --transitions 100 --action-correlation 1.5 --out '" + dir.file("x.bin") + "'");
  EXPECT_EQ(corr.exit_code, 1);
  EXPECT_NE(corr.output.find("--action-correlation"), std::string::npos) << corr.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.bin")));
}

}  // namespace
}  // namespace slgp
