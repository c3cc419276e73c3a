// The Adam optimiser with PyTorch's semantics (torch.optim.Adam, no weight
// decay, no amsgrad): bias-corrected first and second moments, eps added after
// the square root. It updates a fixed list of parameters in place; the caller
// zeroes the gradients after each step (zero_grad, tensor.h). Its state
// (moments and step count) can be exported, imported and stored in a
// Checkpoint for resuming training.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "slgp/engine/nn/tensor.h"

namespace slgp::nn {

struct Checkpoint;

// Hyperparameters are double, like PyTorch's Python floats; the update is float.
struct AdamConfig {
  double learning_rate = 1e-3;  // step size
  double beta1 = 0.9;           // decay of the first-moment (mean) estimate
  double beta2 = 0.999;         // decay of the second-moment (uncentred variance) estimate
  double epsilon = 1e-8;        // added to sqrt(v̂) to avoid division by zero
};

struct AdamState {
  int64_t step = 0;                  // optimiser steps taken so far
  std::vector<Matrix> first_moment;  // m, one per parameter, shaped like it
  std::vector<Matrix> second_moment; // v, one per parameter, shaped like it
};

class Adam {
 public:
  // The parameters must outlive the optimiser and keep their shapes.
  explicit Adam(std::vector<Parameter*> parameters, const AdamConfig& config = {});

  const AdamConfig& config() const { return config_; }
  // For learning-rate schedules; takes effect at the next step.
  void set_learning_rate(double learning_rate) { config_.learning_rate = learning_rate; }

  // One update from the current gradients (does not zero them).
  void step();
  // step() in parts, for a caller that spreads the parameters over threads:
  // begin_step() once, then update(i) once for each parameter index i (in any
  // order, on any thread: each parameter's update reads only its own state).
  void begin_step();
  void update(size_t index);
  const std::vector<Parameter*>& parameters() const { return parameters_; }
  void zero_grad() { nn::zero_grad(parameters_); }

  const AdamState& state() const { return state_; }
  // Throws std::invalid_argument when the moments do not match the parameters.
  void set_state(AdamState state);

  // Stores the state as tensors "NAME.first_moment.I" / "NAME.second_moment.I"
  // and metadata["optimizers"][NAME] (step, config, parameter names).
  void save(Checkpoint& checkpoint, const std::string& name) const;
  // Restores the moments and step count (not the config: the caller's
  // learning rate wins). Throws slgp::Error when the saved state belongs to a
  // different set of parameters.
  void load(const Checkpoint& checkpoint, const std::string& name);

 private:
  std::vector<Parameter*> parameters_;
  AdamConfig config_;
  AdamState state_;
  struct StepConstants {  // of the step begin_step() began
    float step_size = 0, bias_correction2_sqrt = 0, one_minus_beta1 = 0, beta2 = 0, one_minus_beta2 = 0,
          epsilon = 0;
  } constants_;
};

}  // namespace slgp::nn
