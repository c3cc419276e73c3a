// The world model, the action decoder and the safety classifier trained on a
// small generated dataset: losses fall, rollouts track the simulator, the
// classifier separates safe from unsafe steps, checkpoints round-trip, and
// training resumes exactly where it stopped.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/error.h"
#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/train_world_model.h"
#include "slgp/engine/nn/checkpoint.h"
#include "test_util.h"

namespace slgp::models {
namespace {

// Bounds for a model trained a few epochs on 30k transitions (measured values
// are several times better; these catch a broken pipeline, not a slow one).
constexpr double kMaxValidationLoss = 0.05;
constexpr double kMaxOneStepMse = 0.002;
constexpr double kMaxTenStepPositionError = 0.25;
constexpr double kMinClassifierAuc = 0.85;

const data::Dataset& small_dataset() {
  static const data::Dataset dataset = [] {
    data::CollectConfig c;
    c.transitions = 30000;
    c.seed = 11;
    return data::collect(c);
  }();
  return dataset;
}

WorldModelTrainConfig fast_config() { return {.epochs = 6, .seed = 3}; }

WorldModel fresh_model(uint64_t seed = 3) {
  WorldModel model(WorldModelConfig{});
  Rng rng = Rng::stream(seed, 0);
  model.init(rng);
  model.fit_normalizers(data::view(small_dataset()));
  return model;
}

struct TrainedWorldModel {
  WorldModel model;
  TrainingHistory history;
};

const TrainedWorldModel& trained() {
  static const TrainedWorldModel result = [] {
    TrainedWorldModel t{fresh_model(), {}};
    WorldModelTrainer trainer(t.model, data::view(small_dataset()), fast_config(), "", "");
    t.history = run_training(trainer, {}, {.max_epochs = 6, .patience = 20}, nullptr, nullptr, nullptr);
    return t;
  }();
  return result;
}

TEST(WorldModel, ValidationLossFallsBelowBound) {
  const TrainingHistory& h = trained().history;
  ASSERT_EQ(h.completed_epochs(), 6);
  EXPECT_LT(h.best_validation_loss, kMaxValidationLoss);
  EXPECT_LT(h.epochs.back().validation_loss, h.epochs.front().validation_loss);
}

TEST(WorldModel, OneStepAndRolloutTrackTheSimulator) {
  WorldModel model = trained().model;
  const WorldModelMetrics m = evaluate_world_model(model, data::view(small_dataset()), 10);
  EXPECT_LT(m.one_step_mse, kMaxOneStepMse);
  ASSERT_EQ(m.rollout_position_error.size(), 10u);
  EXPECT_GT(m.rollout_windows, 50);
  EXPECT_LT(m.rollout_position_error.back(), kMaxTenStepPositionError);
  EXPECT_LE(m.rollout_position_error.front(), m.rollout_position_error.back() + 1e-9);
}

TEST(WorldModel, CheckpointRoundTripIsExact) {
  test::TempDir dir;
  WorldModel model = trained().model;
  model.save_file(dir.file("wm.ckpt"), {{"note", "test"}});
  WorldModel loaded = WorldModel::load_file(dir.file("wm.ckpt"));
  const auto view = data::view(small_dataset());
  nn::Matrix z1(2, 100), z2(2, 100), n1(4, 100), n2(4, 100);
  model.encode_mean(z1, view.states().leftCols(100), view.next_states().leftCols(100));
  loaded.encode_mean(z2, view.states().leftCols(100), view.next_states().leftCols(100));
  EXPECT_EQ(z1, z2);
  model.predict_next(n1, view.states().leftCols(100), z1);
  loaded.predict_next(n2, view.states().leftCols(100), z2);
  EXPECT_EQ(n1, n2);
}

TEST(WorldModel, ShapeMismatchOnLoadIsAClearError) {
  test::TempDir dir;
  WorldModel model = trained().model;
  nn::Checkpoint checkpoint;
  checkpoint.kind = kWorldModelKind;
  model.save(checkpoint);
  // Claim a wider network than the tensors hold.
  checkpoint.metadata["world_model"]["hidden"] = 64;
  nn::save_checkpoint(dir.file("bad.ckpt"), checkpoint);
  try {
    WorldModel::load_file(dir.file("bad.ckpt"));
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("bad.ckpt"), std::string::npos) << message;
    EXPECT_TRUE(message.find("shape") != std::string::npos || message.find("config") != std::string::npos)
        << message;
  }
  // A classifier file is not a world model.
  SafetyClassifier(StateLatentNetwork(2, 16, 1, model.state_input())).save_file(dir.file("clf.ckpt"), {});
  EXPECT_THROW(WorldModel::load_file(dir.file("clf.ckpt")), Error);
}

TEST(WorldModel, ResumedTrainingEqualsUninterruptedTraining) {
  test::TempDir dir;
  const auto view = data::view(small_dataset());
  WorldModelTrainConfig config = fast_config();
  // Three epochs straight.
  WorldModel straight = fresh_model();
  {
    WorldModelTrainer trainer(straight, view, config, "", "");
    run_training(trainer, {}, {.max_epochs = 3, .patience = 20}, nullptr, nullptr, nullptr);
  }
  // Two epochs, "interrupted", then resumed for the third.
  WorldModel first = fresh_model();
  {
    WorldModelTrainer trainer(first, view, config, dir.file("best.ckpt"), dir.file("state.ckpt"));
    run_training(trainer, {}, {.max_epochs = 2, .patience = 20}, nullptr, nullptr, nullptr);
  }
  WorldModel resumed = fresh_model(99);  // different init: everything must come from the state file
  WorldModelTrainer trainer(resumed, view, config, dir.file("best.ckpt"), dir.file("state.ckpt"));
  TrainingHistory history = trainer.resume(dir.file("state.ckpt"));
  EXPECT_EQ(history.completed_epochs(), 2);
  history = run_training(trainer, history, {.max_epochs = 3, .patience = 20}, nullptr, nullptr, nullptr);
  EXPECT_EQ(history.completed_epochs(), 3);
  nn::Matrix a(2, 50), b(2, 50);
  straight.encode_mean(a, view.states().leftCols(50), view.next_states().leftCols(50));
  resumed.encode_mean(b, view.states().leftCols(50), view.next_states().leftCols(50));
  EXPECT_EQ(a, b);
}

TEST(WorldModel, CancelledTrainingKeepsTheBestCheckpoint) {
  test::TempDir dir;
  const auto view = data::view(small_dataset());
  WorldModel model = fresh_model();
  WorldModelTrainer trainer(model, view, fast_config(), dir.file("best.ckpt"), dir.file("state.ckpt"));
  CancelToken cancel;
  int epochs_seen = 0;
  const TrainingHistory h = run_training(
      trainer, {}, {.max_epochs = 6, .patience = 20},
      [&](const EpochRecord&, const TrainingHistory&) {
        if (++epochs_seen == 2) cancel.requested = true;
      },
      nullptr, &cancel);
  EXPECT_TRUE(h.interrupted);
  EXPECT_EQ(h.completed_epochs(), 2);
  EXPECT_TRUE(std::filesystem::exists(dir.file("best.ckpt")));
  EXPECT_NO_THROW(WorldModel::load_file(dir.file("best.ckpt")));
}

TEST(WorldModel, ResumeOnOtherDataIsRefused) {
  test::TempDir dir;
  const auto view = data::view(small_dataset());
  WorldModel model = fresh_model();
  {
    WorldModelTrainer trainer(model, view, fast_config(), "", dir.file("state.ckpt"), {{"checksum", "a"}});
    run_training(trainer, {}, {.max_epochs = 1, .patience = 20}, nullptr, nullptr, nullptr);
  }
  WorldModelTrainer other(model, view, fast_config(), "", dir.file("state.ckpt"), {{"checksum", "b"}});
  EXPECT_THROW(other.resume(dir.file("state.ckpt")), Error);
}

TEST(ActionDecoder, ExecutesLatentActionsInTheSimulator) {
  WorldModel model = trained().model;
  ActionDecoderTrainConfig config;
  config.labelled_fraction = 0.2;
  config.epochs = 30;
  const ActionDecoderTrainingResult r =
      train_action_decoder(model, data::view(small_dataset()), config, "", {}, nullptr, nullptr, 10);
  EXPECT_GT(r.metrics.labelled_train, 4000);
  EXPECT_LT(r.metrics.action_rmse, 0.35);
  ASSERT_EQ(r.metrics.closed_loop_position_error.size(), 10u);
  EXPECT_LT(r.metrics.closed_loop_position_error.back(), 0.3);
}

TEST(SafetyClassifier, SeparatesSafeFromUnsafeOnHeldOutData) {
  test::TempDir dir;
  WorldModel model = trained().model;
  ClassifierTrainConfig config;
  config.epochs = 8;
  const ClassifierTrainingResult r =
      train_safety_classifier(model, data::view(small_dataset()), config, dir.file("clf.ckpt"),
                              dir.file("state.ckpt"), false, {}, nullptr, nullptr, nullptr);
  EXPECT_GT(r.validation.auc, kMinClassifierAuc);
  EXPECT_GT(r.validation.accuracy, 0.75);
  EXPECT_EQ(r.validation.samples, small_dataset().validation_count());
  // Class weighting balances the classes: each class's total weight over the
  // training split is half the split (w_safe n_safe = w_unsafe n_unsafe = n / 2),
  // and the rarer class weighs more per sample.
  const auto train_view = data::view(small_dataset());
  int64_t n_safe = 0;
  for (int64_t i = 0; i < train_view.train_count; ++i) n_safe += train_view.safe[i] != 0;
  const double n_train = static_cast<double>(train_view.train_count);
  ASSERT_GT(n_safe, 0);
  ASSERT_LT(n_safe, train_view.train_count);
  EXPECT_NEAR(r.weight_safe * static_cast<double>(n_safe), n_train / 2, 1e-6 * n_train);
  EXPECT_NEAR(r.weight_unsafe * (n_train - static_cast<double>(n_safe)), n_train / 2, 1e-6 * n_train);
  EXPECT_EQ(r.weight_safe > r.weight_unsafe, 2 * n_safe < train_view.train_count);
  // The saved classifier predicts what the metrics were computed from.
  SafetyClassifier loaded = SafetyClassifier::load_file(dir.file("clf.ckpt"));
  nn::Matrix z(2, 10), p(1, 10);
  const auto view = data::view(small_dataset());
  model.encode_mean(z, view.states().leftCols(10), view.next_states().leftCols(10));
  loaded.probability_safe(p, view.states().leftCols(10), z);
  EXPECT_TRUE((p.array() >= 0).all() && (p.array() <= 1).all());
}

TEST(SafetyClassifier, ResumedTrainingEqualsUninterruptedTraining) {
  test::TempDir dir;
  WorldModel model = trained().model;
  const auto view = data::view(small_dataset());
  ClassifierTrainConfig config;
  config.epochs = 3;
  train_safety_classifier(model, view, config, dir.file("straight.ckpt"), "", false, {}, nullptr, nullptr, nullptr);
  // Stop after the first epoch, then resume to the third.
  CancelToken cancel;
  const ClassifierTrainingResult first = train_safety_classifier(
      model, view, config, dir.file("resumed.ckpt"), dir.file("state.ckpt"), false, {},
      [&](const EpochRecord&, const TrainingHistory&) { cancel.requested = true; }, nullptr, &cancel);
  ASSERT_TRUE(first.history.interrupted);
  ASSERT_EQ(first.history.completed_epochs(), 1);
  const ClassifierTrainingResult resumed = train_safety_classifier(
      model, view, config, dir.file("resumed.ckpt"), dir.file("state.ckpt"), true, {}, nullptr, nullptr, nullptr);
  EXPECT_EQ(resumed.history.completed_epochs(), 3);
  SafetyClassifier a = SafetyClassifier::load_file(dir.file("straight.ckpt"));
  SafetyClassifier b = SafetyClassifier::load_file(dir.file("resumed.ckpt"));
  nn::Matrix z(2, 50), pa(1, 50), pb(1, 50);
  model.encode_mean(z, view.states().leftCols(50), view.next_states().leftCols(50));
  a.probability_safe(pa, view.states().leftCols(50), z);
  b.probability_safe(pb, view.states().leftCols(50), z);
  EXPECT_EQ(pa, pb);
}

// Data-parallel training (gradient shards, data_parallel.h): one thread,
// two or four give bit-identical models, for the plain world model, the
// MC-dropout one (dropout masks drawn per shard) and the classifier.
TEST(DataParallelTraining, WorldModelIsTheSameAtAnyThreadCount) {
  const auto view = data::view(small_dataset());
  for (const float dropout : {0.0f, 0.1f}) {
    std::vector<std::vector<nn::Matrix>> weights;
    std::vector<double> validation_losses;
    for (const int threads : {1, 2, 4}) {
      WorldModel model(WorldModelConfig{.dropout = dropout, .features = {}});
      Rng rng = Rng::stream(3, 0);
      model.init(rng);
      model.fit_normalizers(view);
      WorldModelTrainConfig config = fast_config();
      config.threads = threads;
      config.batch = 250;  // shards of unequal size (63, 63, 62, 62) and a short last batch
      WorldModelTrainer trainer(model, view, config, "", "");
      const TrainingHistory history = run_training(trainer, {}, {.max_epochs = 1, .patience = 20}, nullptr, nullptr, nullptr);
      validation_losses.push_back(history.epochs.at(0).validation_loss);  // its batches on the workers, summed in order
      std::vector<nn::Matrix> w;
      for (const nn::Parameter* p : model.parameters()) w.push_back(p->value);
      weights.push_back(w);
    }
    for (size_t t = 1; t < weights.size(); ++t) {
      ASSERT_EQ(weights[t].size(), weights[0].size());
      for (size_t i = 0; i < weights[0].size(); ++i) {
        EXPECT_EQ(weights[t][i], weights[0][i]) << "dropout " << dropout << ", parameter " << i;
      }
      EXPECT_EQ(validation_losses[t], validation_losses[0]) << "dropout " << dropout;
    }
    // And training moved the weights (the comparison is not of untouched models).
    WorldModel untouched(WorldModelConfig{.dropout = dropout, .features = {}});
    Rng rng = Rng::stream(3, 0);
    untouched.init(rng);
    EXPECT_NE(untouched.parameters()[0]->value, weights[0][0]);
  }
}

TEST(DataParallelTraining, ClassifierIsTheSameAtAnyThreadCount) {
  const auto view = data::view(small_dataset());
  WorldModel model = trained().model;
  nn::Matrix z(2, 64);
  model.encode_mean(z, view.states().leftCols(64), view.next_states().leftCols(64));
  std::vector<nn::Matrix> predictions;
  for (const int threads : {1, 3}) {
    test::TempDir dir;
    ClassifierTrainConfig config;
    config.epochs = 1;
    config.threads = threads;
    train_safety_classifier(model, view, config, dir.file("clf.ckpt"), "", false, {}, nullptr, nullptr, nullptr);
    SafetyClassifier c = SafetyClassifier::load_file(dir.file("clf.ckpt"));
    nn::Matrix p(1, 64);
    c.probability_safe(p, view.states().leftCols(64), z);
    predictions.push_back(p);
  }
  EXPECT_EQ(predictions[0], predictions[1]);
}

TEST(ClassifierMetrics, HandComputedValues) {
  // Scores and labels (1 = safe): AUC counts the 8 safe/unsafe pairs.
  const std::vector<float> p = {0.9f, 0.8f, 0.3f, 0.6f, 0.2f, 0.55f};
  const std::vector<uint8_t> y = {1, 1, 1, 0, 0, 1};
  // Safe scores {0.9, 0.8, 0.3, 0.55}, unsafe {0.6, 0.2}: pairs won 3+1 + 3+1... count:
  // 0.9 > both, 0.8 > both, 0.3 > 0.2 only, 0.55 > 0.2 only -> 6 of 8.
  EXPECT_DOUBLE_EQ(roc_auc(p, y), 6.0 / 8.0);
  const ClassifierMetrics m = classifier_metrics(p, y, 0.5, 2);
  EXPECT_EQ(m.safe, 4);
  EXPECT_EQ(m.unsafe, 2);
  EXPECT_DOUBLE_EQ(m.acceptance_rate, 4.0 / 6.0);       // 0.9, 0.8, 0.6, 0.55
  EXPECT_DOUBLE_EQ(m.accepted_unsafe_rate, 1.0 / 4.0);  // 0.6 is unsafe
  EXPECT_DOUBLE_EQ(m.false_safe_rate, 1.0 / 2.0);
  EXPECT_DOUBLE_EQ(m.false_unsafe_rate, 1.0 / 4.0);     // 0.3 rejected
  EXPECT_DOUBLE_EQ(m.accuracy, 4.0 / 6.0);
  ASSERT_EQ(m.reliability.size(), 2u);
  EXPECT_EQ(m.reliability[0].count, 2);
  EXPECT_DOUBLE_EQ(m.reliability[0].observed_safe, 0.5);
  // Ties count half.
  EXPECT_DOUBLE_EQ(roc_auc({0.5f, 0.5f}, {1, 0}), 0.5);
}

}  // namespace
}  // namespace slgp::models
