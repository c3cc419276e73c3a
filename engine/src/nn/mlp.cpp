// Mlp: composes the layer kernels over preallocated buffers. Elementwise
// layers run in place (ReLU, dropout and LayerNorm's backward overwrite their
// input), so a hidden layer keeps only its LayerNorm x̂, 1/std and its output.
// ReLU's backward reads the output after dropout: a dropped unit already has
// zero gradient from dropout's backward, and a kept one is positive exactly
// when the ReLU output was.
#include "slgp/engine/nn/mlp.h"

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/cpu_features.h"
#include "slgp/engine/nn/dense_kernels.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/engine/json_number.h"

namespace slgp::nn {
namespace {

void validate(const MlpConfig& config) {
  const auto require = [](bool ok, const std::string& problem) {
    if (!ok) throw Error(fmt::format("invalid network config: {}", problem));
  };
  // Upper bounds keep every size product inside int64 (a damaged checkpoint may ask for anything).
  require(config.input >= 1 && config.input <= 65536, fmt::format("input must be in [1, 65536] (got {})", config.input));
  require(config.output >= 1 && config.output <= 65536,
          fmt::format("output must be in [1, 65536] (got {})", config.output));
  require(config.hidden >= 1 && config.hidden <= 65536,
          fmt::format("hidden must be in [1, 65536] (got {})", config.hidden));
  require(config.hidden_layers >= 0 && config.hidden_layers <= 64,
          fmt::format("hidden_layers must be in [0, 64] (got {})", config.hidden_layers));
  require(config.dropout >= 0.0f && config.dropout < 1.0f,
          fmt::format("dropout must be in [0, 1) (got {})", config.dropout));
}

// Layer by layer: Linear weights and biases, then LayerNorm gains and biases.
template <typename ParameterPointer, typename LinearList, typename NormList>
std::vector<ParameterPointer> collect_parameters(LinearList& linears, NormList& norms) {
  std::vector<ParameterPointer> result;
  for (auto& linear : linears) {
    result.push_back(&linear.weight);
    result.push_back(&linear.bias);
  }
  for (auto& norm : norms) {
    result.push_back(&norm.gain);
    result.push_back(&norm.bias);
  }
  return result;
}

}  // namespace

void to_json(nlohmann::json& json, const MlpConfig& config) {
  // The shortest decimal that reads back as the same float: 0.1, not 0.10000000149
  // (from_chars, unlike stod, ignores the locale).
  const std::string dropout_text = fmt::format("{}", config.dropout);
  double dropout = 0.0;
  std::from_chars(dropout_text.data(), dropout_text.data() + dropout_text.size(), dropout);
  json = nlohmann::json{{"input", config.input},           {"hidden", config.hidden},
                        {"output", config.output},         {"hidden_layers", config.hidden_layers},
                        {"layer_norm", config.layer_norm}, {"dropout", dropout}};
}

void from_json(const nlohmann::json& json, MlpConfig& config) {
  const auto field = [&json](const char* key) -> const nlohmann::json& {
    if (!json.is_object() || !json.contains(key)) throw Error(fmt::format("network config has no field '{}'", key));
    return json.at(key);
  };
  try {
    config.input = json_count(field("input"), "input");
    config.hidden = json_count(field("hidden"), "hidden");
    config.output = json_count(field("output"), "output");
    config.hidden_layers = json_count(field("hidden_layers"), "hidden_layers");
    config.layer_norm = field("layer_norm").get<bool>();
    config.dropout = field("dropout").get<float>();
  } catch (const nlohmann::json::exception& error) {
    throw Error(fmt::format("network config has a field of the wrong type: {}", error.what()));
  }
}

Mlp::Mlp(const MlpConfig& config) : config_(config) {
  validate(config_);
  for (int layer = 0; layer <= config_.hidden_layers; ++layer) {
    const int input = layer == 0 ? config_.input : config_.hidden;
    const int output = layer == config_.hidden_layers ? config_.output : config_.hidden;
    linears_.emplace_back(input, output, fmt::format("linear{}", layer));
    if (config_.layer_norm && layer < config_.hidden_layers) {
      norms_.emplace_back(config_.hidden, fmt::format("norm{}", layer));
    }
  }
}

void Mlp::init(Rng& rng) {
  for (Linear& linear : linears_) linear.init(rng);
  for (LayerNorm& norm : norms_) {
    norm.gain.value.setOnes();
    norm.bias.value.setZero();
  }
}

void Mlp::reserve(int max_batch) {
  if (max_batch < 1) throw std::invalid_argument(fmt::format("Mlp::reserve({}): need at least 1", max_batch));
  if (max_batch <= max_batch_) return;
  max_batch_ = max_batch;
  batch_ = 0;
  const int hidden_layers = config_.hidden_layers;
  const int hidden = config_.hidden;
  const bool has_dropout = config_.dropout > 0.0f;
  input_ = Matrix::Zero(config_.input, max_batch);
  normalized_.assign(config_.layer_norm ? hidden_layers : 0, Matrix::Zero(hidden, max_batch));
  inverse_std_.assign(config_.layer_norm ? hidden_layers : 0, Matrix::Zero(1, max_batch));
  activation_.assign(hidden_layers, Matrix::Zero(hidden, max_batch));
  dropout_mask_.assign(has_dropout ? hidden_layers : 0, Matrix::Zero(hidden, max_batch));
  output_ = Matrix::Zero(config_.output, max_batch);
  for (Matrix& buffer : hidden_grad_) buffer = Matrix::Zero(hidden, max_batch);
  for (Matrix& buffer : predict_hidden_) buffer = Matrix::Zero(hidden, max_batch);
  // (A default-constructed Mlp has no layers.)
  layer_views_.assign(linears_.size(), DenseLayerView{});
  for (size_t layer = 0; layer < linears_.size(); ++layer) {
    layer_views_[layer].inputs = linears_[layer].input();
    layer_views_[layer].outputs = linears_[layer].output();
  }
  chain_scratch_.assign(static_cast<size_t>(dense_chain_scratch(layer_views_)), 0.0f);
}

void Mlp::check_batch(Eigen::Index rows, Eigen::Index cols, int expected_rows, const char* what) const {
  if (rows != expected_rows) {
    throw std::invalid_argument(fmt::format("Mlp: {} has {} rows, expected {}", what, rows, expected_rows));
  }
  if (cols < 1 || cols > max_batch_) {
    throw std::invalid_argument(
        fmt::format("Mlp: {} has {} columns; call reserve() for batches up to that size", what, cols));
  }
}

ConstMatrixRef Mlp::forward(const ConstMatrixRef& x, Rng* dropout_rng) {
  check_batch(x.rows(), x.cols(), config_.input, "forward input");
  dropout_applied_ = training_ && config_.dropout > 0.0f;
  if (dropout_applied_ && dropout_rng == nullptr) {
    throw std::invalid_argument("Mlp::forward: dropout is active, so it needs an Rng for the masks");
  }
  const Eigen::Index n = x.cols();
  batch_ = static_cast<int>(n);
  input_.leftCols(n) = x;
  const Dropout dropout{config_.dropout, true};
  for (int layer = 0; layer < config_.hidden_layers; ++layer) {
    const ConstMatrixRef layer_input = layer == 0 ? input_.leftCols(n) : activation_[layer - 1].leftCols(n);
    MatrixRef activation = activation_[layer].leftCols(n);
    if (config_.layer_norm) {
      MatrixRef normalized = normalized_[layer].leftCols(n);
      linears_[layer].forward(normalized, layer_input);
      norms_[layer].forward(activation, normalized, inverse_std_[layer].leftCols(n), normalized);
    } else {
      linears_[layer].forward(activation, layer_input);
    }
    relu_forward(activation, activation);
    if (dropout_applied_) dropout.forward(activation, dropout_mask_[layer].leftCols(n), activation, *dropout_rng);
  }
  const ConstMatrixRef last_input =
      config_.hidden_layers == 0 ? input_.leftCols(n) : activation_[config_.hidden_layers - 1].leftCols(n);
  linears_.back().forward(output_.leftCols(n), last_input);
  return output_.leftCols(n);
}

void Mlp::backward(const ConstMatrixRef& dy) { backward_into(nullptr, dy); }

void Mlp::backward(MatrixRef dx, const ConstMatrixRef& dy) {
  if (dx.rows() != config_.input || dx.cols() != dy.cols()) {
    throw std::invalid_argument(fmt::format("Mlp::backward: dx is ({}, {}), expected ({}, {})", dx.rows(),
                                            dx.cols(), config_.input, dy.cols()));
  }
  backward_into(&dx, dy);
}

void Mlp::backward_into(MatrixRef* dx, const ConstMatrixRef& dy) {
  if (batch_ == 0) throw std::logic_error("Mlp::backward called before forward");
  check_batch(dy.rows(), dy.cols(), config_.output, "backward dy");
  if (dy.cols() != batch_) {
    throw std::invalid_argument(
        fmt::format("Mlp::backward: dy has {} columns but the last forward had {}", dy.cols(), batch_));
  }
  const Eigen::Index n = batch_;
  // Gradient wrt the output of Linear `layer`: the caller's dy for the last
  // layer, else the buffer written while going back through layer + 1.
  const auto grad_output = [&](int layer) -> ConstMatrixRef {
    if (layer == config_.hidden_layers) return dy;
    return hidden_grad_[(layer + 1) % 2].leftCols(n);
  };
  for (int layer = config_.hidden_layers; layer >= 1; --layer) {
    const int hidden_index = layer - 1;
    MatrixRef grad_hidden = hidden_grad_[layer % 2].leftCols(n);
    linears_[layer].backward(grad_hidden, grad_output(layer), activation_[hidden_index].leftCols(n));
    if (dropout_applied_) dropout_backward(grad_hidden, grad_hidden, dropout_mask_[hidden_index].leftCols(n));
    relu_backward(grad_hidden, grad_hidden, activation_[hidden_index].leftCols(n));
    if (config_.layer_norm) {
      norms_[hidden_index].backward(grad_hidden, grad_hidden, normalized_[hidden_index].leftCols(n),
                                    inverse_std_[hidden_index].leftCols(n));
    }
  }
  if (dx != nullptr) {
    linears_.front().backward(*dx, grad_output(0), input_.leftCols(n));
  } else {
    linears_.front().backward_parameters(grad_output(0), input_.leftCols(n));
  }
}

void Mlp::predict(MatrixRef y, const ConstMatrixRef& x, Rng* mc_dropout_rng) {
  if (max_batch_ == 0) throw std::logic_error("Mlp::predict called before reserve()");
  if (x.rows() != config_.input || y.rows() != config_.output || y.cols() != x.cols()) {
    throw std::invalid_argument(fmt::format("Mlp::predict: x is ({}, {}) and y ({}, {}), expected ({}, n) and ({}, n)",
                                            x.rows(), x.cols(), y.rows(), y.cols(), config_.input, config_.output));
  }
  for (Eigen::Index start = 0; start < x.cols(); start += max_batch_) {
    const Eigen::Index n = std::min<Eigen::Index>(max_batch_, x.cols() - start);
    predict_chunk(y.middleCols(start, n), x.middleCols(start, n), mc_dropout_rng);
  }
}

void Mlp::predict_chunk(MatrixRef y, const ConstMatrixRef& x, Rng* mc_dropout_rng) {
  const Eigen::Index n = x.cols();
  // The layers as the kernels see them, rebuilt each call (parameters may have
  // been reassigned since) into storage sized by reserve().
  for (int layer = 0; layer <= config_.hidden_layers; ++layer) {
    const bool hidden = layer < config_.hidden_layers;
    const bool norm = hidden && config_.layer_norm;
    const Linear& linear = linears_[layer];
    layer_views_[layer] = {linear.weight.value.data(), linear.bias.value.data(),
                           norm ? norms_[layer].gain.value.data() : nullptr,
                           norm ? norms_[layer].bias.value.data() : nullptr, linear.input(), linear.output(), hidden};
  }
  const ConstBlock input{x.data(), x.outerStride()};
  const Block output{y.data(), y.outerStride()};
  if (mc_dropout_rng == nullptr || config_.dropout == 0.0f) {
    if (bf16()) return dense_chain_forward_bf16(output, input, n, layer_views_, bf16_pointers_, chain_scratch_.data());
    return dense_chain_forward(output, input, n, layer_views_, chain_scratch_.data());
  }
  // MC-dropout: layer by layer over the whole chunk, each hidden output then
  // masked in place, so the masks are drawn in the order they always were.
  int current = 0;
  ConstBlock layer_input = input;
  for (int layer = 0; layer < config_.hidden_layers; ++layer) {
    current = 1 - current;
    MatrixRef activation = predict_hidden_[current].leftCols(n);
    dense_forward({activation.data(), activation.outerStride()}, layer_input, n, layer_views_[layer]);
    dropout_in_place(activation, config_.dropout, *mc_dropout_rng);
    layer_input = {activation.data(), activation.outerStride()};
  }
  dense_forward(output, layer_input, n, layer_views_.back());
}

void Mlp::set_bf16(bool on) {
  bf16_weights_.clear();
  bf16_pointers_.clear();
  if (!on) return;
  if (!bf16_available()) throw Error(fmt::format("bf16 needs AVX512-BF16, which this CPU ({}) lacks", cpu_model()));
  for (int layer = 0; layer <= config_.hidden_layers; ++layer) {
    const bool hidden = layer < config_.hidden_layers;
    const bool norm = hidden && config_.layer_norm;
    const Linear& linear = linears_[layer];
    bf16_weights_.push_back(pack_bf16({linear.weight.value.data(), linear.bias.value.data(),
                                       norm ? norms_[layer].gain.value.data() : nullptr,
                                       norm ? norms_[layer].bias.value.data() : nullptr, linear.input(),
                                       linear.output(), hidden}));
  }
  for (const auto& packed : bf16_weights_) bf16_pointers_.push_back(packed.empty() ? nullptr : packed.data());
}

std::vector<Parameter*> Mlp::parameters() { return collect_parameters<Parameter*>(linears_, norms_); }

std::vector<const Parameter*> Mlp::parameters() const {
  return collect_parameters<const Parameter*>(linears_, norms_);
}

void Mlp::zero_grad() { nn::zero_grad(parameters()); }

int64_t Mlp::num_parameters() const {
  int64_t count = 0;
  for (const Linear& linear : linears_) count += linear.weight.value.size() + linear.bias.value.size();
  for (const LayerNorm& norm : norms_) count += norm.gain.value.size() + norm.bias.value.size();
  return count;
}

int64_t Mlp::flops_per_sample() const {
  int64_t flops = 0;
  for (const Linear& linear : linears_) flops += 2 * int64_t{linear.input()} * linear.output();
  return flops;
}

void Mlp::save(Checkpoint& checkpoint, const std::string& name) const {
  checkpoint.metadata["networks"][name] = config_;
  for (const Parameter* parameter : parameters()) {
    checkpoint.add(name + "." + parameter->name, parameter->value);
  }
}

MlpConfig Mlp::saved_config(const Checkpoint& checkpoint, const std::string& name) {
  const nlohmann::json& networks = checkpoint.metadata.value("networks", nlohmann::json::object());
  if (!networks.contains(name)) {
    checkpoint.fail(fmt::format("no network '{}' in the file: {}", name, checkpoint.retrain_hint()));
  }
  try {
    return networks.at(name).get<MlpConfig>();
  } catch (const Error& error) {
    checkpoint.fail(fmt::format("network '{}': {}: {}", name, error.what(), checkpoint.retrain_hint()));
  }
}

void Mlp::load(const Checkpoint& checkpoint, const std::string& name) {
  const MlpConfig saved = saved_config(checkpoint, name);
  std::vector<Parameter*> own_parameters = parameters();
  // Shapes first: a tensor-level message says exactly which layer differs.
  for (Parameter* parameter : own_parameters) {
    checkpoint.get(name + "." + parameter->name, parameter->value.rows(), parameter->value.cols());
  }
  if (!(saved == config_)) {
    const nlohmann::json saved_json = saved;
    const nlohmann::json own_json = config_;
    std::string differences;
    for (const auto& [field, saved_value] : saved_json.items()) {
      if (own_json.at(field) == saved_value) continue;
      differences += fmt::format("{}{} is {} in the file but {} here", differences.empty() ? "" : ", ", field,
                                 saved_value.dump(), own_json.at(field).dump());
    }
    checkpoint.fail(fmt::format("network '{}' has a different config: {}: use the settings it was trained with, "
                                "or {}",
                                name, differences, checkpoint.retrain_hint()));
  }
  for (Parameter* parameter : own_parameters) parameter->value = checkpoint.get(name + "." + parameter->name);
  set_bf16(false);  // a snapshot of other weights would be stale
}

}  // namespace slgp::nn
