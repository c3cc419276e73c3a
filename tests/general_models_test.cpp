// Map-general models (issue 31): the state input a network reads (the
// absolute state exactly as before, egocentric features on the bound map),
// data over many generated maps in one file with every map's text, checkpoints
// that record their features and are accepted on any map, and a world model
// trained on generated maps that predicts the dynamics of a map it never saw.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze_generator.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/state_input.h"
#include "slgp/engine/models/train_world_model.h"
#include "slgp/engine/nn/checkpoint.h"
#include "test_util.h"

namespace slgp::models {
namespace {

using test::TempDir;

const FeatureConfig kEgocentric{FeatureKind::kEgocentric, 8, 4.0f};

std::vector<maze::Maze> generated(uint64_t seed, int count) {
  std::vector<maze::Maze> maps;
  for (int i = 0; i < count; ++i) maps.push_back(maze::generate_map({}, seed, i).maze);
  return maps;
}

nn::Matrix some_states(const maze::Maze& m, int n, uint64_t seed) {
  Rng rng(seed);
  nn::Matrix s(4, n);
  for (int c = 0; c < n; ++c) {
    s(0, c) = rng.uniform(1.0f, static_cast<float>(m.width() - 1));
    s(1, c) = rng.uniform(1.0f, static_cast<float>(m.height() - 1));
    s(2, c) = rng.uniform(-1.0f, 1.0f);
    s(3, c) = rng.uniform(-1.0f, 1.0f);
  }
  return s;
}

TEST(StateInput, TheAbsoluteStateIsTheNormalisedStateAndNeedsNoMap) {
  StateInput input;
  nn::Matrix mean(4, 1), scale(4, 1);
  mean << 9.5f, 9.0f, 0.1f, -0.2f;
  scale << 5.0f, 4.0f, 1.5f, 0.5f;
  input.set_normalizer({mean, scale});
  EXPECT_FALSE(input.map_general());
  const nn::Matrix s = some_states(maze::bundled_colordoor(), 50, 1);
  nn::Matrix x(4, 50), expected(4, 50);
  input.make(x, s);  // no map bound
  input.normalizer().normalize(expected, s);
  EXPECT_EQ(x, expected);
  EXPECT_THROW(input.set_normalizer({nn::Matrix::Zero(12, 1), nn::Matrix::Ones(12, 1)}), Error);
}

TEST(StateInput, EgocentricFeaturesNeedABoundMapAndAreTheMapsFeatures) {
  StateInput input(kEgocentric);
  ASSERT_TRUE(input.map_general());
  ASSERT_EQ(input.dim(), 12);
  const maze::Maze m = generated(5, 1).front();
  const nn::Matrix s = some_states(m, 40, 2);
  nn::Matrix x(12, 40);
  try {
    input.make(x, s);
    FAIL() << "an unbound map-general input computed features";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no map bound"), std::string::npos) << e.what();
  }
  input.bind(m);
  input.make(x, s);  // identity normaliser: the raw features
  nn::Matrix expected(12, 40);
  compute_features(kEgocentric, m, s, expected);
  EXPECT_EQ(x, expected);
  // Bound to another map, the same states read other surroundings.
  input.bind(maze::bundled_colordoor());
  nn::Matrix other(12, 40);
  input.make(other, s);
  EXPECT_NE(other.bottomRows(8), expected.bottomRows(8));
  EXPECT_EQ(other.topRows(4), expected.topRows(4)) << "velocity and position in the cell do not depend on the map";
}

TEST(StateInput, DataOverManyMapsAreReadEachOnItsOwnMap) {
  const std::vector<maze::Maze> maps = generated(7, 2);
  const nn::Matrix a = some_states(maps[0], 30, 3), b = some_states(maps[1], 20, 4);
  nn::Matrix states(4, 50);
  states << a, b;
  TransitionView view;
  view.state = states.data();
  view.next_state = states.data();
  view.count = 50;
  view.train_count = 50;
  view.maps = {{0, 30, &maps[0]}, {30, 50, &maps[1]}};
  const StateInput input(kEgocentric);
  const nn::Matrix x = input.make_for(view, 10, 45);
  nn::Matrix fa(12, 30), fb(12, 20);
  compute_features(kEgocentric, maps[0], a, fa);
  compute_features(kEgocentric, maps[1], b, fb);
  EXPECT_EQ(x.leftCols(20), fa.rightCols(20));
  EXPECT_EQ(x.rightCols(15), fb.leftCols(15));
  view.maps.clear();
  EXPECT_THROW((void)input.make_for(view, 0, 50), Error) << "features without the maps of the data";
}

data::CollectConfig small_collection(int64_t transitions, uint64_t seed) {
  data::CollectConfig c;
  c.transitions = transitions;
  c.seed = seed;
  c.threads = 2;
  return c;
}

TEST(DataOverManyMaps, RoundTripsWithEveryMapTextAndSplit) {
  const std::vector<maze::Maze> maps = generated(11, 3);
  const data::Dataset d = data::collect_many(maps, small_collection(9000, 4));
  ASSERT_EQ(d.maps.size(), 3u);
  EXPECT_EQ(d.size(), 9000);
  int64_t train = 0, validation = 0;
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(d.maps[k].id.hash, maps[k].hash());
    EXPECT_EQ(d.maps[k].text, maps[k].text());
    EXPECT_GT(d.maps[k].validation, 0);
    train += d.maps[k].train;
    validation += d.maps[k].validation;
  }
  EXPECT_EQ(train, d.train_count);
  EXPECT_EQ(train + validation, d.size());
  EXPECT_EQ(d.map, data::map_set_id(d.maps));
  // Every transition starts off the walls of its own map.
  const std::vector<maze::Maze> parsed = data::dataset_mazes(d);
  const TransitionView view = data::view(d, parsed);
  ASSERT_EQ(view.maps.size(), 6u);
  for (const MapRange& r : view.maps) {
    for (int64_t t = r.begin; t < r.end; ++t) {
      ASSERT_FALSE(r.maze->disc_overlaps_wall(d.state[static_cast<size_t>(4 * t)], d.state[static_cast<size_t>(4 * t + 1)]))
          << "transition " << t << " of " << r.maze->name();
    }
  }
  // The same seed, the same data.
  EXPECT_EQ(data::collect_many(maps, small_collection(9000, 4)).state, d.state);

  TempDir dir;
  data::save_dataset(dir.file("many.bin"), d);
  const data::Dataset back = data::load_dataset(dir.file("many.bin"));
  EXPECT_EQ(back.map, d.map);
  ASSERT_EQ(back.maps.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(back.maps[k].text, d.maps[k].text);
    EXPECT_EQ(back.maps[k].train, d.maps[k].train);
    EXPECT_EQ(back.maps[k].validation, d.maps[k].validation);
  }
  EXPECT_EQ(back.state, d.state);
  EXPECT_EQ(back.episode, d.episode);
  EXPECT_EQ(data::provenance(back), data::provenance(d));
  EXPECT_TRUE(data::provenance(back).contains("maps"));
}

TEST(DataOverManyMaps, ADamagedMapTableIsRefusedAndOneMapStaysVersion2) {
  const std::vector<maze::Maze> maps = generated(11, 2);
  TempDir dir;
  data::save_dataset(dir.file("many.bin"), data::collect_many(maps, small_collection(4000, 1)));
  std::string bytes;
  {
    std::ifstream in(dir.file("many.bin"), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // A character of the first map's text (it starts after the header and the table's first fixed fields).
  const size_t text = bytes.find(maps[0].text().substr(0, 20));
  ASSERT_NE(text, std::string::npos);
  bytes[text + 5] ^= 0x20;
  {
    std::ofstream out(dir.file("damaged.bin"), std::ios::binary);
    out << bytes;
  }
  try {
    (void)data::load_dataset(dir.file("damaged.bin"));
    FAIL() << "a damaged map text was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("map 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)data::collect_many({}, small_collection(4000, 1)), Error);
  EXPECT_THROW((void)data::collect_many(maps, small_collection(300, 1)), Error) << "fewer than two episodes a map";

  // Data of one map keep the version-2 layout: no table.
  data::save_dataset(dir.file("one.bin"), data::collect(maps[0], small_collection(2000, 1)));
  std::ifstream one(dir.file("one.bin"), std::ios::binary);
  char header[12];
  one.read(header, 12);
  uint32_t version = 0;
  std::memcpy(&version, header + 8, 4);
  EXPECT_EQ(version, 2u);
}

TEST(GeneralModels, ACheckpointRecordsItsFeaturesAndAnyMapAcceptsIt) {
  TempDir dir;
  WorldModel general(WorldModelConfig{.hidden = 16, .latent = 2, .dropout = 0.0f, .features = kEgocentric});
  general.save_file(dir.file("general.ckpt"), {{"data", {{"map", map_entry(maze::bundled_colordoor())}}}});
  const nn::Checkpoint saved = nn::load_checkpoint(dir.file("general.ckpt"), kWorldModelKind);
  EXPECT_EQ(checkpoint_features(saved), kEgocentric);
  const maze::Maze other = generated(3, 1).front();
  EXPECT_FALSE(model_map_problem(saved, "general.ckpt", other).has_value());
  const WorldModel back = WorldModel::load_file(dir.file("general.ckpt"));
  EXPECT_EQ(back.config().features, kEgocentric);
  EXPECT_EQ(back.state_input().dim(), 12);

  // A per-map checkpoint records no features (as before issue 31) and belongs to its map.
  WorldModel per_map(WorldModelConfig{.hidden = 16, .latent = 2, .dropout = 0.0f, .features = {}});
  per_map.save_file(dir.file("per_map.ckpt"), {{"data", {{"map", map_entry(maze::bundled_colordoor())}}}});
  const nn::Checkpoint absolute = nn::load_checkpoint(dir.file("per_map.ckpt"), kWorldModelKind);
  EXPECT_FALSE(absolute.metadata.at("world_model").contains("features"));
  EXPECT_EQ(checkpoint_features(absolute).kind, FeatureKind::kAbsolute);
  EXPECT_TRUE(model_map_problem(absolute, "per_map.ckpt", other).has_value());
}

// Models on egocentric features trained on data over generated maps
// predicts a map it never saw (other generator seed) about as well as the maps
// it was trained on; one on the absolute state, trained on the same data,
// does not know where the new map's walls are.
TEST(GeneralModels, ModelsTrainedOnGeneratedMapsReadANewMap) {
  const std::vector<maze::Maze> train_maps = generated(21, 8);
  const data::Dataset d = data::collect_many(train_maps, small_collection(80000, 2));
  const std::vector<maze::Maze> parsed = data::dataset_mazes(d);
  const TransitionView view = data::view(d, parsed);
  const maze::Maze unseen = generated(99, 1).front();
  const data::Dataset fresh = data::collect(unseen, small_collection(6000, 3));
  const TransitionView unseen_view = data::view(fresh, unseen);

  auto train = [&](const FeatureConfig& features) {
    WorldModel model(WorldModelConfig{.features = features});
    Rng rng = Rng::stream(5, 0);
    model.init(rng);
    model.fit_normalizers(view);
    WorldModelTrainer trainer(model, view, {.epochs = 6, .seed = 5, .threads = 2}, "", "");
    (void)run_training(trainer, {}, {.max_epochs = 6, .patience = 20}, nullptr, nullptr, nullptr);
    return model;
  };
  WorldModel general = train(kEgocentric);
  const WorldModelMetrics seen = evaluate_world_model(general, view, 10);
  const WorldModelMetrics new_map = evaluate_world_model(general, unseen_view, 10);
  ASSERT_GT(new_map.rollout_windows, 20);
  EXPECT_LT(new_map.one_step_mse, 0.002);
  EXPECT_LT(new_map.rollout_position_error.back(), 0.25);
  EXPECT_LT(new_map.rollout_position_error.back(), 2.0 * seen.rollout_position_error.back() + 0.02);

  // Where the walls are is the classifier's question: trained on the same
  // data, the one on features tells the new map's unsafe steps apart, the
  // one on the absolute state judges them by where the training maps' walls were.
  auto classifier_accuracy = [&](WorldModel& model, const std::string& path) {
    (void)train_safety_classifier(model, view, {.epochs = 4, .seed = 6, .threads = 2}, path, "", false, {}, nullptr,
                                  nullptr, nullptr);
    SafetyClassifier classifier = SafetyClassifier::load_file(path);
    classifier.network().bind(unseen);
    model.bind(unseen);
    const Eigen::Index n = fresh.size();
    nn::Matrix z(model.latent(), n), p(1, n);
    model.encode_mean(z, unseen_view.states(), unseen_view.next_states());
    classifier.probability_safe(p, unseen_view.states(), z);
    return classifier_metrics(std::vector<float>(p.data(), p.data() + n), fresh.safe).accuracy;
  };
  TempDir dir;
  WorldModel absolute = train(FeatureConfig{});
  const double general_accuracy = classifier_accuracy(general, dir.file("general.ckpt"));
  const double absolute_accuracy = classifier_accuracy(absolute, dir.file("absolute.ckpt"));
  std::printf("classifier accuracy on the new map: features %.4f, absolute state %.4f\n", general_accuracy,
              absolute_accuracy);
  EXPECT_GT(general_accuracy, 0.95);
  EXPECT_GT(general_accuracy, absolute_accuracy + 0.05)
      << "the absolute state judges a new map's safety as well as features do";
}

}  // namespace
}  // namespace slgp::models

namespace slgp::test {
namespace {

// The whole path a user takes for models that read any map, on a few small
// generated maps at small sizes: data over the maps, egocentric models, τ
// certified across them (the scope printed and recorded), and an episode on
// a map none of them saw, its output naming what τ covers.
TEST(GeneralModelsCli, TrainedOnGeneratedMapsCalibratedAcrossThemAndPlannedOnANewOne) {
  TempDir dir;
  const std::string d = dir.path().string();
  auto ok = [](const CommandResult& r) {
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return r;
  };
  ok(run_slgp("maps generate --seed 31 --count 3 --out " + d + "/maps"));
  ok(run_slgp("maps generate --seed 77 --count 1 --out " + d + "/new"));
  ok(run_slgp("collect --maps " + d + "/maps --transitions 30000 --seed 1 --threads 2 --out " + d + "/data.bin"));
  const CommandResult info = ok(run_slgp("data info " + d + "/data.bin"));
  EXPECT_NE(info.output.find("gen-31-2"), std::string::npos) << info.output;
  ok(run_slgp("train-wm --data " + d + "/data.bin --out " + d + "/wm --features egocentric --epochs 3 " +
              "--decoder-epochs 3 --threads 2"));
  ok(run_slgp("train-clf --data " + d + "/data.bin --wm " + d + "/wm --out " + d + "/clf --epochs 3 --threads 2"));
  const std::string small = " --set samples=64 --set horizon=10 --threads 2";
  const CommandResult calibrated =
      ok(run_slgp("calibrate --wm " + d + "/wm --clf " + d + "/clf --data " + d + "/data.bin --maps " + d +
                  "/maps --out " + d + "/calib --samples 1500 --target-fsr 0.3" + small));
  EXPECT_NE(calibrated.output.find("certified over 3 maps drawn from the generator"), std::string::npos)
      << calibrated.output;
  const CommandResult planned =
      ok(run_slgp("evaluate --map " + d + "/new/gen-77-0.map --wm " + d + "/wm --clf " + d + "/clf --calib " + d +
                  "/calib --methods slgp --episodes 2 --max-steps 300" + small));
  EXPECT_NE(planned.output.find("certified over 3 maps drawn from the generator"), std::string::npos)
      << planned.output;
  EXPECT_NE(planned.output.find("success"), std::string::npos) << planned.output;

  // The absolute state of many maps is no map's: train-wm refuses it.
  const CommandResult mixed = run_slgp("train-wm --data " + d + "/data.bin --out " + d + "/wm-mixed --epochs 1");
  EXPECT_NE(mixed.exit_code, 0);
  EXPECT_NE(mixed.output.find("--features egocentric"), std::string::npos) << mixed.output;
  EXPECT_FALSE(std::filesystem::exists(d + "/wm-mixed/world_model.ckpt"));

  // Per-map models plan on their own map only: calibrate --maps refuses them, saying why.
  const std::string one = d + "/maps/gen-31-0.map";
  ok(run_slgp("collect --map " + one + " --transitions 3000 --out " + d + "/one.bin"));
  ok(run_slgp("train-wm --data " + d + "/one.bin --map " + one + " --out " + d + "/one --epochs 1 --decoder-epochs 1"));
  ok(run_slgp("train-clf --data " + d + "/one.bin --map " + one + " --wm " + d + "/one --out " + d + "/one --epochs 1"));
  const CommandResult refused = run_slgp("calibrate --map " + one + " --wm " + d + "/one --clf " + d + "/one --data " +
                                         d + "/one.bin --maps " + d + "/maps --out " + d + "/calib2" + small);
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("read the absolute state of the map 'gen-31-0'"), std::string::npos)
      << refused.output;
}

}  // namespace
}  // namespace slgp::test

namespace slgp::test {
namespace {

// `slgp train-general --quick`: every phase, its markers and manifest, a
// re-run that skips them, other settings refused, the job files; then the
// result as the bundled general models (SLGP_ASSETS searched first): a map
// without models of its own plans with them and says so, --models forces a
// choice, and --models map on such a map says what to do.
TEST(GeneralModelsCli, TrainGeneralRunsEveryPhaseAndItsModelsAreChosenForAMapWithoutItsOwn) {
  TempDir dir;
  const std::string d = dir.path().string();
  const std::string out = d + "/assets/models/general";
  const CommandResult trained = run_slgp("train-general --quick --out " + out + " --threads 2");
  ASSERT_EQ(trained.exit_code, 0) << trained.output;
  for (const char* phase : {"maps", "collect", "wm", "clf", "calibrate"}) {
    EXPECT_TRUE(std::filesystem::exists(out + "/phases/" + std::string(phase) + ".json")) << phase;
  }
  EXPECT_TRUE(std::filesystem::exists(out + "/MANIFEST.json"));
  const nlohmann::json threshold = nlohmann::json::parse(std::ifstream(out + "/calib/threshold.json"));
  EXPECT_EQ(threshold.at("scope").at("kind"), "generated maps");
  EXPECT_EQ(threshold.at("scope").at("count"), 2);
  const nlohmann::json report = nlohmann::json::parse(std::ifstream(out + "/calib/report.json"));
  EXPECT_EQ(report.at("held_out_maps").at("scope").at("count"), 2);
  EXPECT_GT(report.at("held_out_maps").at("steps").get<int>(), 1000);

  const CommandResult again = run_slgp("train-general --quick --out " + out + " --threads 2");
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("0 phases run, 5 already done"), std::string::npos) << again.output;
  const CommandResult other = run_slgp("train-general --quick --seed 5 --out " + out);
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find("other settings"), std::string::npos) << other.output;
  const CommandResult jobs = run_slgp("train-general --quick --out " + out + " --emit-jobs");
  EXPECT_EQ(jobs.exit_code, 0) << jobs.output;
  EXPECT_TRUE(std::filesystem::exists(out + "/jobs/stage5_calibrate.txt"));

  ASSERT_EQ(run_slgp("maps generate --seed 77 --count 1 --out " + d + "/new").exit_code, 0);
  const std::string env = "SLGP_ASSETS='" + d + "/assets' ";
  const std::string small = " --methods slgp --episodes 1 --max-steps 50 --set samples=64 --set horizon=10";
  const CommandResult general = run_shell(env + "'" + SLGP_SLGP_EXE + "' evaluate --map " + d + "/new/gen-77-0.map" + small);
  EXPECT_EQ(general.exit_code, 0) << general.output;
  EXPECT_NE(general.output.find("models: bundled general models (assets/models/general), on the map 'gen-77-0', which "
                                "has no models of its own"),
            std::string::npos)
      << general.output;
  EXPECT_NE(general.output.find("certified over 2 maps drawn from the generator"), std::string::npos) << general.output;
  const CommandResult forced = run_shell(env + "'" + SLGP_SLGP_EXE + "' evaluate --models general" + small);
  EXPECT_EQ(forced.exit_code, 0) << forced.output;
  EXPECT_NE(forced.output.find("on the map 'colordoor' (--models general)"), std::string::npos) << forced.output;
  const CommandResult own = run_shell(env + "'" + SLGP_SLGP_EXE + "' evaluate --models map --map " + d +
                                      "/new/gen-77-0.map" + small);
  EXPECT_NE(own.exit_code, 0);
  EXPECT_NE(own.output.find("slgp prepare"), std::string::npos) << own.output;
  EXPECT_NE(own.output.find("drop --models map"), std::string::npos) << own.output;
}

}  // namespace
}  // namespace slgp::test
