#include "slgp/engine/models/action_decoder.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/models/supervised_trainer.h"
#include "slgp/engine/models/train_world_model.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::models {

void ActionDecoder::act(nn::MatrixRef a, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z) {
  network_.forward(a, s, z);
  a = a.cwiseMax(-1.0f).cwiseMin(1.0f);
}

void ActionDecoder::save_file(const std::string& path, const nlohmann::json& extra_metadata) const {
  network_.save_file(path, kActionDecoderKind, extra_metadata);
}

ActionDecoder ActionDecoder::load_file(const std::string& path) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(path, kActionDecoderKind, "slgp train-wm");
  StateLatentNetwork network = StateLatentNetwork::from_checkpoint(checkpoint);
  if (network.output() != kActionDim) checkpoint.fail("an action decoder has 2 outputs; " + checkpoint.retrain_hint());
  return ActionDecoder(std::move(network));
}

nlohmann::json to_json(const ActionDecoderTrainConfig& c) {
  return {{"labelled_fraction", c.labelled_fraction}, {"epochs", c.epochs}, {"batch", c.batch},
          {"learning_rate", c.learning_rate},         {"patience", c.patience}, {"hidden", c.hidden},
          {"seed", c.seed}};
}

nlohmann::json to_json(const ActionDecoderMetrics& m) {
  return {{"labelled_train", m.labelled_train},
          {"labelled_validation", m.labelled_validation},
          {"action_rmse", m.action_rmse},
          {"action_mae", m.action_mae},
          {"closed_loop_horizon", m.horizon},
          {"closed_loop_windows", m.windows},
          {"closed_loop_position_error", m.closed_loop_position_error},
          {"closed_loop_mse", m.closed_loop_mse}};
}

namespace {

// Indices in [begin, end) chosen with probability `fraction` each (at least one).
std::vector<int64_t> labelled_subset(int64_t begin, int64_t end, double fraction, Rng& rng) {
  std::vector<int64_t> chosen;
  for (int64_t i = begin; i < end; ++i) {
    if (rng.uniform() < fraction) chosen.push_back(i);
  }
  if (chosen.empty() && end > begin) chosen.push_back(begin + static_cast<int64_t>(rng.uniform_int(end - begin)));
  return chosen;
}

}  // namespace

ActionDecoderTrainingResult train_action_decoder(WorldModel& world_model, const TransitionView& data,
                                                 const ActionDecoderTrainConfig& config,
                                                 const std::string& best_path, const nlohmann::json& provenance,
                                                 const EpochFn& on_epoch, const CancelToken* cancel, int horizon) {
  if (!(config.labelled_fraction > 0 && config.labelled_fraction <= 1)) {
    throw Error(fmt::format("--labelled-fraction must be in (0, 1] (got {})", config.labelled_fraction));
  }
  Rng subset_rng = Rng::stream(config.seed, 1000);
  const std::vector<int64_t> train_ids = labelled_subset(0, data.train_count, config.labelled_fraction, subset_rng);
  const std::vector<int64_t> val_ids =
      labelled_subset(data.train_count, data.count, config.labelled_fraction, subset_rng);
  const int latent = world_model.latent();

  StateLatentNetwork network(latent, config.hidden, kActionDim, world_model.state_input());
  Rng init_rng = Rng::stream(config.seed, 1001);
  network.net().init(init_rng);

  // Inputs of the transitions `ids` (ascending), each part on its own map.
  auto gather = [&](const std::vector<int64_t>& ids, nn::Matrix& inputs, nn::Matrix& targets) {
    const auto m = static_cast<Eigen::Index>(ids.size());
    targets.resize(kActionDim, m);
    inputs.resize(network.input_dim(), m);
    if (ids.empty()) return;
    for_each_map_range(data, ids.front(), ids.back() + 1, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
      const auto first = std::lower_bound(ids.begin(), ids.end(), begin);
      const auto last = std::lower_bound(first, ids.end(), end);
      const Eigen::Index offset = first - ids.begin(), k_count = last - first;
      if (k_count == 0) return;
      if (maze != nullptr) {
        world_model.bind(*maze);
        network.bind(*maze);
      }
      nn::Matrix s(kStateDim, k_count), s_next(kStateDim, k_count), z(latent, k_count);
      for (Eigen::Index k = 0; k < k_count; ++k) {
        const int64_t id = ids[static_cast<size_t>(offset + k)];
        s.col(k) = data.states().col(id);
        s_next.col(k) = data.next_states().col(id);
        targets.col(offset + k) = data.actions().col(id);
      }
      world_model.encode_mean(z, s, s_next);
      network.make_input(inputs.middleCols(offset, k_count), s, z);
    });
  };
  nn::Matrix train_inputs, train_targets, val_inputs, val_targets;
  gather(train_ids, train_inputs, train_targets);
  gather(val_ids, val_inputs, val_targets);

  const nlohmann::json metadata = {{"training", to_json(config)}, {"data", provenance}};
  auto save_best = [&](const TrainingHistory& history, const nn::Adam&) {
    if (best_path.empty()) return;
    nlohmann::json meta = metadata;
    meta["best_epoch"] = history.best_epoch;
    meta["best_validation_loss"] = history.best_validation_loss;
    network.save_file(best_path, kActionDecoderKind, meta);
  };
  SupervisedTrainer trainer(network.net(), SupervisedLoss::kMse,
                            {.batch = config.batch,
                             .learning_rate = config.learning_rate,
                             .seed = config.seed,
                             .threads = config.threads},
                            std::move(train_inputs), std::move(train_targets), std::move(val_inputs),
                            std::move(val_targets), save_best, nullptr);
  ActionDecoderTrainingResult result;
  result.history = run_training(trainer, {}, {.max_epochs = config.epochs, .patience = config.patience}, on_epoch,
                                nullptr, cancel);
  if (result.history.interrupted) return result;
  ActionDecoder best = best_path.empty() ? ActionDecoder(network) : ActionDecoder::load_file(best_path);
  result.metrics = evaluate_action_decoder(best, world_model, data, horizon);
  result.metrics.labelled_train = static_cast<int64_t>(train_ids.size());
  result.metrics.labelled_validation = static_cast<int64_t>(val_ids.size());
  return result;
}

ActionDecoderMetrics evaluate_action_decoder(ActionDecoder& decoder, WorldModel& world_model,
                                             const TransitionView& data, int horizon) {
  ActionDecoderMetrics m;
  const int latent = world_model.latent();
  const std::vector<int64_t> windows = validation_windows(data, horizon);
  m.horizon = horizon;
  m.windows = static_cast<int>(windows.size());
  // Sums over the validation split, each part on its own map (the bundled
  // ColorDoor where the data record none, as before maps); then means.
  double squared = 0, absolute = 0;
  std::vector<double> loop_squared(windows.empty() ? 0 : static_cast<size_t>(horizon), 0.0);
  std::vector<double> loop_position(loop_squared.size(), 0.0);
  for_each_map_range(data, data.train_count, data.count, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    const maze::Maze& map = maze != nullptr ? *maze : maze::bundled_colordoor();
    world_model.bind(map);
    decoder.network().bind(map);
    const Eigen::Index n = end - begin;
    const auto s = data.states().middleCols(begin, n);
    nn::Matrix z(latent, n), a(kActionDim, n);
    world_model.encode_mean(z, s, data.next_states().middleCols(begin, n));
    decoder.act(a, s, z);
    const Eigen::ArrayXXd error = (a - data.actions().middleCols(begin, n)).cast<double>().array();
    squared += error.square().sum();
    absolute += error.abs().sum();

    std::vector<int64_t> here;  // the windows that start in this part (one episode, one map)
    for (const int64_t w : windows) {
      if (w >= begin && w < end) here.push_back(w);
    }
    if (here.empty()) return;
    const auto w = static_cast<Eigen::Index>(here.size());
    nn::Matrix sim(kStateDim, w), recorded(kStateDim, w), recorded_next(kStateDim, w), zw(latent, w),
        actions(kActionDim, w);
    for (Eigen::Index k = 0; k < w; ++k) sim.col(k) = data.states().col(here[k]);
    for (int step = 0; step < horizon; ++step) {
      for (Eigen::Index k = 0; k < w; ++k) {
        recorded.col(k) = data.states().col(here[k] + step);
        recorded_next.col(k) = data.next_states().col(here[k] + step);
      }
      world_model.encode_mean(zw, recorded, recorded_next);
      decoder.act(actions, sim, zw);
      for (Eigen::Index k = 0; k < w; ++k) {
        const maze::StepResult r = map.step({sim(0, k), sim(1, k), sim(2, k), sim(3, k)}, {actions(0, k), actions(1, k)});
        sim.col(k) << r.next.x, r.next.y, r.next.vx, r.next.vy;
      }
      const Eigen::ArrayXXd diff = (sim - recorded_next).cast<double>().array();
      loop_squared[static_cast<size_t>(step)] += diff.square().sum();
      loop_position[static_cast<size_t>(step)] += diff.topRows(2).square().colwise().sum().sqrt().sum();
    }
  });
  const double values = static_cast<double>(data.count - data.train_count) * kActionDim;
  m.action_rmse = std::sqrt(squared / values);
  m.action_mae = absolute / values;
  for (size_t step = 0; step < loop_squared.size(); ++step) {
    m.closed_loop_mse.push_back(loop_squared[step] / (static_cast<double>(windows.size()) * kStateDim));
    m.closed_loop_position_error.push_back(loop_position[step] / static_cast<double>(windows.size()));
  }
  return m;
}

}  // namespace slgp::models
