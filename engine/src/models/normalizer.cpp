#include "slgp/engine/models/normalizer.h"

namespace slgp::models {

Normalizer Normalizer::fit(const nn::ConstMatrixRef& x, float floor) {
  Normalizer n;
  const Eigen::Index d = x.rows();
  n.mean.resize(d, 1);
  n.std.resize(d, 1);
  for (Eigen::Index r = 0; r < d; ++r) {
    double sum = 0, sum2 = 0;
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const double v = x(r, c);
      sum += v;
      sum2 += v * v;
    }
    const double count = std::max<double>(1.0, static_cast<double>(x.cols()));
    const double mean = sum / count;
    const double variance = std::max(0.0, sum2 / count - mean * mean);
    n.mean(r, 0) = static_cast<float>(mean);
    n.std(r, 0) = std::max(floor, static_cast<float>(std::sqrt(variance)));
  }
  return n;
}

void Normalizer::normalize(nn::MatrixRef y, const nn::ConstMatrixRef& x) const {
  y = (x.colwise() - mean.col(0)).array().colwise() / std.col(0).array();
}

void Normalizer::denormalize(nn::MatrixRef y, const nn::ConstMatrixRef& x) const {
  y = (x.array().colwise() * std.col(0).array()).matrix().colwise() + mean.col(0);
}

void Normalizer::save(nn::Checkpoint& checkpoint, const std::string& name) const {
  checkpoint.add(name + ".mean", mean);
  checkpoint.add(name + ".std", std);
}

Normalizer Normalizer::load(const nn::Checkpoint& checkpoint, const std::string& name, int dim) {
  Normalizer n;
  n.mean = checkpoint.get(name + ".mean", dim, 1);
  n.std = checkpoint.get(name + ".std", dim, 1);
  if ((n.std.array() <= 0.0f).any()) checkpoint.fail("normaliser " + name + " has a non-positive std");
  return n;
}

}  // namespace slgp::models
