// Adam update and its checkpoint form. The per-element arithmetic mirrors
// torch.optim.Adam's single-tensor path: m.lerp_(g, 1 - beta1),
// v = beta2 v + (1 - beta2) g^2, p -= lr / bc1 * m / (sqrt(v) / sqrt(bc2) + eps).

// GCC 12 flags Eigen's AVX-512 packet code with false -Wmaybe-uninitialized
// warnings (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "slgp/engine/nn/adam.h"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

#include "slgp/engine/nn/checkpoint.h"

namespace slgp::nn {
namespace {

std::string moment_tensor_name(const std::string& name, const char* moment, size_t index) {
  return fmt::format("{}.{}.{}", name, moment, index);
}

}  // namespace

Adam::Adam(std::vector<Parameter*> parameters, const AdamConfig& config)
    : parameters_(std::move(parameters)), config_(config) {
  for (const Parameter* parameter : parameters_) {
    state_.first_moment.push_back(Matrix::Zero(parameter->value.rows(), parameter->value.cols()));
    state_.second_moment.push_back(Matrix::Zero(parameter->value.rows(), parameter->value.cols()));
  }
}

void Adam::step() {
  begin_step();
  for (size_t p = 0; p < parameters_.size(); ++p) update(p);
}

void Adam::begin_step() {
  ++state_.step;
  const double step = static_cast<double>(state_.step);
  const double bias_correction1 = 1.0 - std::pow(config_.beta1, step);
  constants_.step_size = static_cast<float>(config_.learning_rate / bias_correction1);
  constants_.bias_correction2_sqrt = static_cast<float>(std::sqrt(1.0 - std::pow(config_.beta2, step)));
  constants_.one_minus_beta1 = static_cast<float>(1.0 - config_.beta1);
  constants_.beta2 = static_cast<float>(config_.beta2);
  constants_.one_minus_beta2 = static_cast<float>(1.0 - config_.beta2);
  constants_.epsilon = static_cast<float>(config_.epsilon);
}

void Adam::update(size_t p) {
  const StepConstants& c = constants_;
  auto value = parameters_[p]->value.array();
  const auto grad = parameters_[p]->grad.array();
  auto first = state_.first_moment[p].array();
  auto second = state_.second_moment[p].array();
  first += c.one_minus_beta1 * (grad - first);
  second = c.beta2 * second + c.one_minus_beta2 * grad.square();
  value -= c.step_size * first / (second.sqrt() / c.bias_correction2_sqrt + c.epsilon);
}

void Adam::set_state(AdamState state) {
  if (state.first_moment.size() != parameters_.size() || state.second_moment.size() != parameters_.size()) {
    throw std::invalid_argument("Adam state has a different number of parameters");
  }
  for (size_t p = 0; p < parameters_.size(); ++p) {
    const Matrix& value = parameters_[p]->value;
    for (const Matrix* moment : {&state.first_moment[p], &state.second_moment[p]}) {
      if (moment->rows() != value.rows() || moment->cols() != value.cols()) {
        throw std::invalid_argument(fmt::format("Adam state for '{}' has the wrong shape", parameters_[p]->name));
      }
    }
  }
  state_ = std::move(state);
}

void Adam::save(Checkpoint& checkpoint, const std::string& name) const {
  nlohmann::json parameter_names = nlohmann::json::array();
  for (const Parameter* parameter : parameters_) parameter_names.push_back(parameter->name);
  checkpoint.metadata["optimizers"][name] = {
      {"type", "adam"},
      {"step", state_.step},
      {"learning_rate", config_.learning_rate},
      {"beta1", config_.beta1},
      {"beta2", config_.beta2},
      {"epsilon", config_.epsilon},
      {"parameters", parameter_names},
  };
  for (size_t p = 0; p < parameters_.size(); ++p) {
    checkpoint.add(moment_tensor_name(name, "first_moment", p), state_.first_moment[p]);
    checkpoint.add(moment_tensor_name(name, "second_moment", p), state_.second_moment[p]);
  }
}

void Adam::load(const Checkpoint& checkpoint, const std::string& name) {
  const nlohmann::json& optimizers = checkpoint.metadata.value("optimizers", nlohmann::json::object());
  if (!optimizers.contains(name)) {
    checkpoint.fail(fmt::format("no optimizer state '{}' to resume from: start a new run or {}", name,
                                checkpoint.retrain_hint()));
  }
  const nlohmann::json& saved = optimizers.at(name);
  const size_t saved_count = saved.value("parameters", nlohmann::json::array()).size();
  if (saved_count != parameters_.size()) {
    checkpoint.fail(fmt::format("optimizer state '{}' is for {} parameters but this model has {}: {}", name,
                                saved_count, parameters_.size(), checkpoint.retrain_hint()));
  }
  AdamState state;
  state.step = saved.value("step", int64_t{0});
  for (size_t p = 0; p < parameters_.size(); ++p) {
    const Matrix& value = parameters_[p]->value;
    state.first_moment.push_back(
        checkpoint.get(moment_tensor_name(name, "first_moment", p), value.rows(), value.cols()));
    state.second_moment.push_back(
        checkpoint.get(moment_tensor_name(name, "second_moment", p), value.rows(), value.cols()));
  }
  state_ = std::move(state);
}

}  // namespace slgp::nn
