// A multilayer perceptron built from the layers in layers.h:
//   [Linear -> LayerNorm? -> ReLU -> Dropout?] x hidden_layers -> Linear
// with a workspace allocated once by reserve(), so training steps and planning
// queries of any batch size up to the reserved maximum never allocate. It owns
// its parameters and activations; losses, optimisers and the training loop
// live elsewhere. Not thread-safe: give each thread its own copy.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/nn/dense_kernels.h"
#include "slgp/engine/nn/layers.h"
#include "slgp/engine/nn/tensor.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {

struct Checkpoint;

struct MlpConfig {
  int input = 0;           // features per input sample
  int hidden = 128;        // width of every hidden layer
  int output = 0;          // features per output sample
  int hidden_layers = 2;   // hidden layers; the network has hidden_layers + 1 Linear layers
  bool layer_norm = true;  // LayerNorm after each hidden Linear, before its ReLU
  float dropout = 0.0f;    // dropout probability after each hidden ReLU; 0 disables dropout

  bool operator==(const MlpConfig&) const = default;
};

void to_json(nlohmann::json& json, const MlpConfig& config);
// Throws slgp::Error naming a missing or mistyped field.
void from_json(const nlohmann::json& json, MlpConfig& config);

class Mlp {
 public:
  Mlp() = default;
  // Throws slgp::Error for an invalid config. Weights start at zero: call init().
  explicit Mlp(const MlpConfig& config);

  const MlpConfig& config() const { return config_; }
  // PyTorch's default initialisation, layer by layer (weights, then biases).
  void init(Rng& rng);
  // Allocates every activation and gradient buffer for batches of up to
  // max_batch samples. Call again to grow; nothing else allocates.
  void reserve(int max_batch);
  int max_batch() const { return max_batch_; }

  // Dropout mode for forward(): applied while training (the default), skipped
  // otherwise. predict() decides per call.
  void set_training(bool training) { training_ = training; }
  // The network's input is mostly zeros (Linear::sparse_input on the first
  // layer): training's forward and weight gradient skip the zeros, same bits.
  void set_sparse_input(bool sparse) { linears_.front().sparse_input = sparse; }
  bool training() const { return training_; }

  // Training forward of x (input, n), n <= max_batch(): keeps what backward
  // needs and returns a view of the output (output, n), valid until the next
  // forward. `dropout_rng` draws the dropout masks and is required when dropout
  // is active (training and config().dropout > 0).
  ConstMatrixRef forward(const ConstMatrixRef& x, Rng* dropout_rng = nullptr);
  // Backward of the last forward from dy (output, n): ADDS to every parameter
  // gradient. The second form also writes the input gradient dx (input, n).
  void backward(const ConstMatrixRef& dy);
  void backward(MatrixRef dx, const ConstMatrixRef& dy);

  // Inference for planning: y (output, n) from x (input, n) for any n, in
  // chunks of max_batch() columns, through the dense kernels of
  // dense_kernels.h (their summation order, the same bits on every
  // instruction set; within rounding of forward()); does not disturb a
  // pending backward. With
  // `mc_dropout_rng` (and config().dropout > 0) each call draws fresh dropout
  // masks (MC-dropout), chunk by chunk and layer by layer, so the masks depend
  // on the Rng's state and on max_batch(); without it dropout is off.
  void predict(MatrixRef y, const ConstMatrixRef& x, Rng* mc_dropout_rng = nullptr);
  // predict() in bf16 (dense_kernels_bf16.h; AVX512-BF16 only): packs the
  // hidden layers' weights now, a snapshot (set it again after changing the
  // weights; load() goes back to FP32); false returns to FP32. MC-dropout
  // prediction stays FP32.
  void set_bf16(bool on);
  bool bf16() const { return !bf16_pointers_.empty(); }

  // All Linear weights and biases (linearI.weight, linearI.bias), then all
  // LayerNorm gains and biases (normI.gain, normI.bias).
  std::vector<Parameter*> parameters();
  std::vector<const Parameter*> parameters() const;
  void zero_grad();
  int64_t num_parameters() const;
  // Multiply-adds of the Linear layers counted as 2 FLOPs: sum of 2 * in * out.
  // A training step (forward and backward) costs about 3 times this.
  int64_t flops_per_sample() const;

  // Stores the parameters as "NAME.linear0.weight", ... and the config as
  // metadata["networks"][NAME].
  void save(Checkpoint& checkpoint, const std::string& name) const;
  // Loads parameters saved under NAME. Throws slgp::Error when the network is
  // missing, a tensor is missing or has another shape (naming the tensor and
  // both shapes), or the saved config differs from config().
  void load(const Checkpoint& checkpoint, const std::string& name);
  // The config saved under NAME, to build a matching Mlp before load().
  static MlpConfig saved_config(const Checkpoint& checkpoint, const std::string& name);

 private:
  void check_batch(Eigen::Index rows, Eigen::Index cols, int expected_rows, const char* what) const;
  void backward_into(MatrixRef* dx, const ConstMatrixRef& dy);
  void predict_chunk(MatrixRef y, const ConstMatrixRef& x, Rng* mc_dropout_rng);

  MlpConfig config_;
  std::vector<Linear> linears_;    // hidden_layers + 1
  std::vector<LayerNorm> norms_;   // hidden_layers when layer_norm, else empty
  bool training_ = true;
  int max_batch_ = 0;
  int batch_ = 0;                  // columns of the last forward; 0 before any
  bool dropout_applied_ = false;   // whether the last forward drew dropout masks

  // Workspace, B = max_batch_, H = config_.hidden, one entry per hidden layer.
  Matrix input_;                      // (input, B): copy of the last forward's x
  std::vector<Matrix> normalized_;    // (H, B): Linear output, then x̂ of LayerNorm
  std::vector<Matrix> inverse_std_;   // (1, B): LayerNorm 1 / sqrt(var + eps)
  std::vector<Matrix> activation_;    // (H, B): after ReLU and dropout, next layer's input
  std::vector<Matrix> dropout_mask_;  // (H, B): only when config_.dropout > 0
  Matrix output_;                     // (output, B)
  Matrix hidden_grad_[2];             // (H, B): gradients, alternating between layers
  Matrix predict_hidden_[2];          // (H, B): predict()'s activations under MC-dropout, alternating
  std::vector<DenseLayerView> layer_views_;  // hidden_layers + 1: the layers as predict()'s kernels see them
  std::vector<float> chain_scratch_;         // dense_chain_scratch(layer_views_) floats
  std::vector<std::vector<uint16_t>> bf16_weights_;  // set_bf16: pack_bf16 of each layer (empty: FP32)
  std::vector<const uint16_t*> bf16_pointers_;       // one per layer (null: FP32), empty when not bf16
};

}  // namespace slgp::nn
