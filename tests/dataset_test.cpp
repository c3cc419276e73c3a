// The random-policy dataset: collection, its binary file, and the errors a
// damaged file gives.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "slgp/data/aggregate.h"
#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/data/dataset_info.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"
#include "slgp/render/assets.h"
#include "test_util.h"

namespace slgp::data {
namespace {

CollectConfig small_config(uint64_t seed = 5) {
  CollectConfig c;
  c.transitions = 5000;
  c.seed = seed;
  c.episode_length = 50;
  return c;
}

void expect_same(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.next_state, b.next_state);
  EXPECT_EQ(a.safe, b.safe);
  EXPECT_EQ(a.collision, b.collision);
  EXPECT_EQ(a.episode, b.episode);
  EXPECT_EQ(a.train_count, b.train_count);
}

std::string error_of(const std::string& path) {
  try {
    load_dataset(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(Collect, SameSeedSameDataAtAnyThreadCount) {
  CollectConfig one = small_config();
  CollectConfig two = small_config();
  two.threads = 2;
  expect_same(collect(one), collect(two));
  const Dataset other = collect(small_config(6));
  EXPECT_NE(collect(one).state, other.state);
}

TEST(Collect, TransitionsAreTheSimulatorsAndEpisodesChain) {
  const Dataset d = collect(small_config());
  ASSERT_EQ(d.size(), 5000);
  EXPECT_EQ(d.episode_count, 100);
  for (int64_t k = 0; k < d.size(); ++k) {
    const float* s = &d.state[k * 4];
    const colordoor::StepResult r = colordoor::step({s[0], s[1], s[2], s[3]}, {d.action[k * 2], d.action[k * 2 + 1]});
    ASSERT_EQ(r.next.x, d.next_state[k * 4]);
    ASSERT_EQ(r.next.y, d.next_state[k * 4 + 1]);
    ASSERT_EQ(r.next.vx, d.next_state[k * 4 + 2]);
    ASSERT_EQ(r.next.vy, d.next_state[k * 4 + 3]);
    ASSERT_EQ(r.safe, d.safe[k] == 1);
    ASSERT_EQ(r.collision, d.collision[k] == 1);
    ASSERT_LE(std::abs(d.action[k * 2]), 1.0f);
    ASSERT_FALSE(colordoor::disc_overlaps_wall(s[0], s[1]));
    if (k + 1 < d.size() && d.episode[k + 1] == d.episode[k]) {
      ASSERT_EQ(d.next_state[k * 4], d.state[(k + 1) * 4]);
    }
  }
}

TEST(Collect, ValidationSplitIsWholeTrailingEpisodes) {
  const Dataset d = collect(small_config());
  EXPECT_EQ(d.train_count, 4500);
  EXPECT_NE(d.episode[d.train_count - 1], d.episode[d.train_count]);
}

TEST(Collect, CoversEveryRoomAndDoorWithBothLabels) {
  CollectConfig c = small_config();
  c.transitions = 50000;
  const DatasetInfo info = summarize(collect(c));
  for (const auto& region : info.regions) {
    EXPECT_GT(region.transitions, 0) << region.name;
    EXPECT_EQ(region.cells_visited, region.cells_total) << region.name;
  }
  for (const auto& door : info.doors) {
    EXPECT_GT(door.crossings_up, 0) << door.wall << " " << door.color;
    EXPECT_GT(door.crossings_down, 0) << door.wall << " " << door.color;
  }
  EXPECT_GT(info.unsafe_fraction, 0.1);
  EXPECT_LT(info.unsafe_fraction, 0.9);
  EXPECT_GT(info.collision_fraction, 0.0);
}

TEST(Collect, BadConfigIsAnError) {
  CollectConfig c = small_config();
  c.action_correlation = 1.0f;
  EXPECT_THROW(collect(c), Error);
  c = small_config();
  c.episode_length = 0;
  EXPECT_THROW(collect(c), Error);
}

TEST(Collect, CancelledCollectionThrows) {
  CancelToken cancel;
  cancel.requested = true;
  EXPECT_THROW(collect(small_config(), {}, &cancel), Cancelled);
}

TEST(DatasetFile, RoundTrip) {
  test::TempDir dir;
  const Dataset d = collect(small_config());
  save_dataset(dir.file("d.bin"), d);
  const Dataset back = load_dataset(dir.file("d.bin"));
  expect_same(d, back);
  EXPECT_EQ(back.config.seed, d.config.seed);
  EXPECT_EQ(back.config.episode_length, d.config.episode_length);
  EXPECT_EQ(back.episode_count, d.episode_count);
}

class DamagedFile : public ::testing::Test {
 protected:
  void SetUp() override {
    CollectConfig c = small_config();
    c.transitions = 300;
    save_dataset(path_, collect(c));
    bytes_ = read_bytes(path_);
  }
  test::TempDir dir_;
  std::string path_ = dir_.file("d.bin");
  std::string bytes_;
};

TEST_F(DamagedFile, Truncated) {
  write_bytes(path_, bytes_.substr(0, bytes_.size() - 100));
  EXPECT_NE(error_of(path_).find("truncated"), std::string::npos) << error_of(path_);
  write_bytes(path_, bytes_.substr(0, 20));
  EXPECT_NE(error_of(path_).find("truncated"), std::string::npos) << error_of(path_);
}

TEST_F(DamagedFile, Corrupted) {
  bytes_[bytes_.size() / 2] ^= 0x40;
  write_bytes(path_, bytes_);
  EXPECT_NE(error_of(path_).find("checksum"), std::string::npos) << error_of(path_);
}

TEST_F(DamagedFile, WrongMagic) {
  bytes_[0] = 'X';
  write_bytes(path_, bytes_);
  EXPECT_NE(error_of(path_).find("not an SLGP dataset"), std::string::npos) << error_of(path_);
}

TEST_F(DamagedFile, WrongVersion) {
  bytes_[8] = 9;
  write_bytes(path_, bytes_);
  const std::string message = error_of(path_);
  EXPECT_NE(message.find("version 9"), std::string::npos) << message;
  EXPECT_NE(message.find("newer build"), std::string::npos) << message;
}

TEST_F(DamagedFile, TrailingBytes) {
  write_bytes(path_, bytes_ + "extra");
  EXPECT_NE(error_of(path_).find("unexpected bytes"), std::string::npos) << error_of(path_);
}

TEST_F(DamagedFile, Empty) {
  write_bytes(path_, "");
  EXPECT_NE(error_of(path_).find("not an SLGP dataset"), std::string::npos) << error_of(path_);
}

// Version 2 records the map; a version-1 file (no map fields: 40 bytes fewer
// after the collection parameters) is read as collected on the bundled
// ColorDoor, the only maze when it was written.
TEST_F(DamagedFile, TheMapIsRecordedAndVersionOneFilesAreColorDoor) {
  const Dataset v2 = load_dataset(path_);
  EXPECT_EQ(v2.map, bundled_map_id());
  const maze::Maze three = maze::Maze::load(render::find_asset("maps/three-walls.map").string());
  CollectConfig c = small_config();
  c.transitions = 300;
  const Dataset on_three = collect(three, c);
  EXPECT_EQ(on_three.map.name, "three-walls");
  save_dataset(dir_.file("three.bin"), on_three);
  EXPECT_EQ(load_dataset(dir_.file("three.bin")).map, on_three.map);
  EXPECT_EQ(provenance(on_three)["map"]["name"], "three-walls");

  constexpr size_t kMapFieldsAt = 8 + 4 * 3 + 8 * 4 + 4 * 3, kMapFieldsBytes = 8 + 32;
  std::string v1 = bytes_.substr(0, kMapFieldsAt) + bytes_.substr(kMapFieldsAt + kMapFieldsBytes);
  v1[8] = 1;
  v1.resize(v1.size() - sizeof(uint64_t));
  const uint64_t checksum = checksum64(v1.data(), v1.size());
  v1.append(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
  write_bytes(path_, v1);
  const Dataset old = load_dataset(path_);
  EXPECT_EQ(old.map, bundled_map_id());
  expect_same(old, v2);
}

// The header's map name goes into JSON (provenance, data info --json): bytes
// that are no map name are a damaged file, even under a valid checksum
// (fuzz finding 10: invalid UTF-8 there escaped as a JSON type error).
TEST_F(DamagedFile, AMapNameThatIsNoneIsRefused) {
  constexpr size_t kMapNameAt = 8 + 4 * 3 + 8 * 4 + 4 * 3 + 8;
  for (const std::string& name : {std::string("bad\x95"), std::string("two words"), std::string()}) {
    std::string damaged = bytes_;
    std::fill_n(damaged.begin() + kMapNameAt, 32, '\0');
    std::copy(name.begin(), name.end(), damaged.begin() + kMapNameAt);
    damaged.resize(damaged.size() - sizeof(uint64_t));
    const uint64_t checksum = checksum64(damaged.data(), damaged.size());
    damaged.append(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
    write_bytes(path_, damaged);
    EXPECT_NE(error_of(path_).find("the header's map name is not one"), std::string::npos) << error_of(path_);
  }
}

TEST(Aggregate, PlannerStepsJoinTrainAndValidationInLayout) {
  Dataset base;
  base.resize(5);
  base.train_count = 3;
  base.episode_count = 2;
  for (int i = 0; i < 5; ++i) {
    base.state[4 * i] = static_cast<float>(i);
    base.safe[i] = 1;
    base.episode[i] = i < 3 ? 0 : 1;
  }
  calibration::PlannerSteps steps;
  for (int i = 0; i < 4; ++i) {  // episodes 0, 0, 1, 1
    steps.state.insert(steps.state.end(), {100.0f + i, 0, 0, 0});
    steps.next_state.insert(steps.next_state.end(), {0, 0, 0, 0});
    steps.action.insert(steps.action.end(), {0.5f, -0.5f});
    steps.safe.push_back(i % 2);
    steps.collision.push_back(0);
    steps.episode.push_back(i / 2);
  }
  const Dataset out = aggregate_planner_steps(base, steps, [](uint32_t e) { return e == 1; });
  ASSERT_EQ(out.size(), 9);
  EXPECT_EQ(out.train_count, 5);  // 3 base + planner episode 0
  const std::vector<float> x = {0, 1, 2, 100, 101, 3, 4, 102, 103};
  for (int i = 0; i < 9; ++i) EXPECT_EQ(out.state[4 * i], x[i]) << i;
  EXPECT_EQ(out.episode[3], 2u);  // planner episodes after the base's
  EXPECT_EQ(out.episode[8], 3u);
  EXPECT_EQ(out.episode_count, 4);
  EXPECT_EQ(out.action[2 * 3], 0.5f);
  EXPECT_EQ(out.safe[4], 1);

  steps.action.pop_back();
  EXPECT_THROW(aggregate_planner_steps(base, steps, [](uint32_t) { return false; }), Error);
}

}  // namespace
}  // namespace slgp::data
