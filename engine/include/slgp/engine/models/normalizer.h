// Per-feature affine normalisation (x - mean) / std, fitted on training data
// and stored beside the network it feeds.
#pragma once

#include <string>

#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/tensor.h"

namespace slgp::models {

struct Normalizer {
  nn::Matrix mean;  // (d, 1)
  nn::Matrix std;   // (d, 1), every entry > 0

  int dim() const { return static_cast<int>(mean.rows()); }
  // Fits mean and std over the columns of x (d, n); a std below `floor` is raised to it.
  static Normalizer fit(const nn::ConstMatrixRef& x, float floor = 1e-6f);
  // y (d, n) = (x - mean) / std; y may alias x.
  void normalize(nn::MatrixRef y, const nn::ConstMatrixRef& x) const;
  // y (d, n) = x * std + mean; y may alias x.
  void denormalize(nn::MatrixRef y, const nn::ConstMatrixRef& x) const;

  void save(nn::Checkpoint& checkpoint, const std::string& name) const;
  static Normalizer load(const nn::Checkpoint& checkpoint, const std::string& name, int dim);
};

}  // namespace slgp::models
