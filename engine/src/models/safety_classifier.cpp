#include "slgp/engine/models/safety_classifier.h"

#include "slgp/engine/models/model_map.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/models/supervised_trainer.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::models {

void SafetyClassifier::probability_safe(nn::MatrixRef p, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z) {
  network_.forward(p, s, z);
  p = (1.0f + (-p.array()).exp()).inverse().matrix();
}

void SafetyClassifier::save_file(const std::string& path, const nlohmann::json& extra_metadata) const {
  network_.save_file(path, kSafetyClassifierKind, extra_metadata);
}

SafetyClassifier SafetyClassifier::load_file(const std::string& path) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(path, kSafetyClassifierKind, "slgp train-clf");
  StateLatentNetwork network = StateLatentNetwork::from_checkpoint(checkpoint);
  if (network.output() != 1) checkpoint.fail("a safety classifier has one output; " + checkpoint.retrain_hint());
  return SafetyClassifier(std::move(network));
}

nlohmann::json to_json(const ClassifierTrainConfig& c) {
  return {{"epochs", c.epochs},   {"batch", c.batch},
          {"learning_rate", c.learning_rate}, {"patience", c.patience},
          {"hidden", c.hidden},   {"class_weighting", c.class_weighting},
          {"seed", c.seed}};
}

nlohmann::json to_json(const ClassifierMetrics& m) {
  nlohmann::json bins = nlohmann::json::array();
  for (const ReliabilityBin& b : m.reliability) {
    bins.push_back({{"lower", b.lower},
                    {"upper", b.upper},
                    {"count", b.count},
                    {"mean_predicted", b.mean_predicted},
                    {"observed_safe", b.observed_safe}});
  }
  return {{"samples", m.samples},
          {"safe", m.safe},
          {"unsafe", m.unsafe},
          {"threshold", m.threshold},
          {"accuracy", m.accuracy},
          {"auc", m.auc},
          {"false_safe_rate", m.false_safe_rate},
          {"false_unsafe_rate", m.false_unsafe_rate},
          {"accepted_unsafe_rate", m.accepted_unsafe_rate},
          {"acceptance_rate", m.acceptance_rate},
          {"brier", m.brier},
          {"expected_calibration_error", m.expected_calibration_error},
          {"reliability", bins}};
}

double roc_auc(const std::vector<float>& score, const std::vector<uint8_t>& label) {
  const size_t n = score.size();
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] < score[b]; });
  // Mann-Whitney U with average ranks for ties.
  double positive_rank_sum = 0;
  int64_t positives = 0;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j < n && score[order[j]] == score[order[i]]) ++j;
    const double average_rank = 0.5 * static_cast<double>(i + 1 + j);  // ranks i+1 .. j
    for (size_t k = i; k < j; ++k) {
      if (label[order[k]]) {
        positive_rank_sum += average_rank;
        ++positives;
      }
    }
    i = j;
  }
  const int64_t negatives = static_cast<int64_t>(n) - positives;
  if (positives == 0 || negatives == 0) return 0.5;
  const double u = positive_rank_sum - 0.5 * static_cast<double>(positives) * static_cast<double>(positives + 1);
  return u / (static_cast<double>(positives) * static_cast<double>(negatives));
}

ClassifierMetrics classifier_metrics(const std::vector<float>& p, const std::vector<uint8_t>& safe, double threshold,
                                     int bins) {
  ClassifierMetrics m;
  m.threshold = threshold;
  m.samples = static_cast<int64_t>(p.size());
  int64_t true_safe = 0, true_unsafe = 0, accepted = 0, accepted_unsafe = 0, rejected_safe = 0;
  double brier = 0;
  m.reliability.resize(static_cast<size_t>(bins));
  std::vector<double> predicted_sum(static_cast<size_t>(bins), 0.0), safe_count(static_cast<size_t>(bins), 0.0);
  for (size_t i = 0; i < p.size(); ++i) {
    const bool is_safe = safe[i] != 0;
    const bool accept = p[i] >= threshold;
    m.safe += is_safe;
    accepted += accept;
    if (accept && is_safe) ++true_safe;
    if (!accept && !is_safe) ++true_unsafe;
    if (accept && !is_safe) ++accepted_unsafe;
    if (!accept && is_safe) ++rejected_safe;
    brier += (p[i] - (is_safe ? 1.0 : 0.0)) * (p[i] - (is_safe ? 1.0 : 0.0));
    const int bin = std::clamp(static_cast<int>(p[i] * bins), 0, bins - 1);
    ++m.reliability[static_cast<size_t>(bin)].count;
    predicted_sum[static_cast<size_t>(bin)] += p[i];
    safe_count[static_cast<size_t>(bin)] += is_safe;
  }
  m.unsafe = m.samples - m.safe;
  const auto ratio = [](int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : 0.0; };
  m.accuracy = ratio(true_safe + true_unsafe, m.samples);
  m.false_safe_rate = ratio(accepted_unsafe, m.unsafe);
  m.false_unsafe_rate = ratio(rejected_safe, m.safe);
  m.accepted_unsafe_rate = ratio(accepted_unsafe, accepted);
  m.acceptance_rate = ratio(accepted, m.samples);
  m.brier = m.samples > 0 ? brier / static_cast<double>(m.samples) : 0.0;
  m.auc = roc_auc(p, safe);
  double ece = 0;
  for (int b = 0; b < bins; ++b) {
    ReliabilityBin& bin = m.reliability[static_cast<size_t>(b)];
    bin.lower = static_cast<double>(b) / bins;
    bin.upper = static_cast<double>(b + 1) / bins;
    if (bin.count > 0) {
      bin.mean_predicted = predicted_sum[static_cast<size_t>(b)] / static_cast<double>(bin.count);
      bin.observed_safe = safe_count[static_cast<size_t>(b)] / static_cast<double>(bin.count);
      ece += static_cast<double>(bin.count) / static_cast<double>(m.samples) *
             std::abs(bin.mean_predicted - bin.observed_safe);
    }
  }
  m.expected_calibration_error = ece;
  return m;
}

ClassifierTrainingResult train_safety_classifier(WorldModel& world_model, const TransitionView& data,
                                                 const ClassifierTrainConfig& config, const std::string& best_path,
                                                 const std::string& state_path, bool resume,
                                                 const nlohmann::json& provenance, const EpochFn& on_epoch,
                                                 const ProgressFn& batch_progress, const CancelToken* cancel) {
  if (config.epochs <= 0 || config.patience <= 0 || config.hidden <= 0) {
    throw Error(fmt::format("--epochs, --patience and --hidden must be positive (got {}, {}, {})", config.epochs,
                            config.patience, config.hidden));
  }
  const int latent = world_model.latent();
  const Eigen::Index n = data.count, n_train = data.train_count, n_val = n - n_train;
  // Re-encode every transition through the world model's encoder (z = mean).
  // Each part of the data on its own map.
  StateLatentNetwork network(latent, config.hidden, 1, world_model.state_input());
  Rng init_rng = Rng::stream(config.seed, 0);
  network.net().init(init_rng);
  nn::Matrix z(latent, n), inputs(network.input_dim(), n), targets(1, n);
  for_each_map_range(data, 0, n, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    if (maze != nullptr) {
      world_model.bind(*maze);
      network.bind(*maze);
    }
    const Eigen::Index m = end - begin;
    world_model.encode_mean(z.middleCols(begin, m), data.states().middleCols(begin, m),
                            data.next_states().middleCols(begin, m));
    network.make_input(inputs.middleCols(begin, m), data.states().middleCols(begin, m), z.middleCols(begin, m));
  });
  int64_t n_safe_train = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    targets(0, i) = data.safe[i] ? 1.0f : 0.0f;
    if (i < n_train) n_safe_train += data.safe[i] != 0;
  }
  ClassifierTrainingResult result;
  if (config.class_weighting && n_safe_train > 0 && n_safe_train < n_train) {
    result.weight_safe = static_cast<double>(n_train) / (2.0 * static_cast<double>(n_safe_train));
    result.weight_unsafe = static_cast<double>(n_train) / (2.0 * static_cast<double>(n_train - n_safe_train));
  }
  const nlohmann::json metadata = {{"training", to_json(config)},
                                   {"class_weights", {{"safe", result.weight_safe}, {"unsafe", result.weight_unsafe}}},
                                   {"data", provenance}};

  SupervisedConfig supervised{.batch = config.batch,
                              .learning_rate = config.learning_rate,
                              .seed = config.seed,
                              .weight_positive = static_cast<float>(result.weight_safe),
                              .weight_negative = static_cast<float>(result.weight_unsafe),
                              .threads = config.threads};
  auto save_best = [&](const TrainingHistory& history, const nn::Adam&) {
    if (best_path.empty()) return;
    nlohmann::json meta = metadata;
    meta["best_epoch"] = history.best_epoch;
    meta["best_validation_loss"] = history.best_validation_loss;
    network.save_file(best_path, kSafetyClassifierKind, meta);
  };
  auto save_state = [&](const TrainingHistory& history, const nn::Adam& adam) {
    if (state_path.empty()) return;
    nn::Checkpoint checkpoint;
    checkpoint.kind = kSafetyClassifierTrainingKind;
    checkpoint.metadata = metadata;
    checkpoint.metadata["history"] = to_json(history);
    network.save(checkpoint);
    adam.save(checkpoint, "adam");
    nn::save_checkpoint(state_path, checkpoint);
  };
  SupervisedTrainer trainer(network.net(), SupervisedLoss::kWeightedBce, supervised, inputs.leftCols(n_train),
                            targets.leftCols(n_train), inputs.rightCols(n_val), targets.rightCols(n_val), save_best,
                            save_state);
  inputs.resize(0, 0);
  TrainingHistory history;
  if (resume) {
    const nn::Checkpoint state = nn::load_checkpoint(state_path, kSafetyClassifierTrainingKind, "slgp train-clf");
    // Epoch limit and patience may change on resume; everything else must match.
    auto fixed_part = [](nlohmann::json training) {
      training.erase("epochs");
      training.erase("patience");
      return training;
    };
    if (!same_data(state.metadata.value("data", nlohmann::json()), provenance) ||
        fixed_part(state.metadata.value("training", nlohmann::json())) != fixed_part(metadata["training"])) {
      state.fail("it belongs to another dataset or configuration; drop --resume to start afresh");
    }
    network.load(state);
    history = trainer.resume(state);
  }
  result.history = run_training(trainer, history, {.max_epochs = config.epochs, .patience = config.patience},
                                on_epoch, batch_progress, cancel);
  if (result.history.interrupted) return result;

  // Metrics of the best weights on the validation split.
  SafetyClassifier best = best_path.empty() ? SafetyClassifier(network) : SafetyClassifier::load_file(best_path);
  nn::Matrix p(1, n_val);
  for_each_map_range(data, n_train, n, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    if (maze != nullptr) best.network().bind(*maze);
    const Eigen::Index m = end - begin;
    best.probability_safe(p.middleCols(begin - n_train, m), data.states().middleCols(begin, m), z.middleCols(begin, m));
  });
  std::vector<float> probability(p.data(), p.data() + n_val);
  std::vector<uint8_t> labels(data.safe + n_train, data.safe + n);
  result.validation = classifier_metrics(probability, labels);
  return result;
}

}  // namespace slgp::models
