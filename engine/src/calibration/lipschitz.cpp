#include "slgp/engine/calibration/lipschitz.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace slgp::calibration {
namespace {
constexpr int kChunk = 1024;
}  // namespace

namespace {

// ‖∂c/∂s‖ (and its position part) by central differences: for networks on
// map-general features, which are piecewise linear in the state (ray
// distances change slope where a ray meets another wall face), so a
// difference over a small step is the derivative away from those seams.
std::vector<float> difference_norms(models::StateLatentNetwork& network, const float* state, const float* latent,
                                    int64_t n, std::vector<float>* position_norms) {
  constexpr float kStep = 1e-3f;
  const int d = network.latent();
  std::vector<float> norms(static_cast<size_t>(n));
  if (position_norms) position_norms->assign(static_cast<size_t>(n), 0.0f);
  nn::Matrix s(4, 2 * kChunk), z(d, 2 * kChunk), logit(1, 2 * kChunk);
  for (int64_t start = 0; start < n; start += kChunk) {
    const auto m = static_cast<Eigen::Index>(std::min<int64_t>(kChunk, n - start));
    const Eigen::Map<const nn::Matrix> s0(state + 4 * start, 4, m);
    const Eigen::Map<const nn::Matrix> z0(latent + d * start, d, m);
    std::vector<std::array<double, 4>> grad(static_cast<size_t>(m));
    for (int k = 0; k < models::kStateDim; ++k) {
      s.leftCols(m) = s0;
      s.middleCols(m, m) = s0;
      s.row(k).head(m).array() += kStep;
      s.row(k).segment(m, m).array() -= kStep;
      z.leftCols(m) = z0;
      z.middleCols(m, m) = z0;
      network.forward(logit.leftCols(2 * m), s.leftCols(2 * m), z.leftCols(2 * m));
      for (Eigen::Index j = 0; j < m; ++j) {
        const double up = 1.0 / (1.0 + std::exp(-static_cast<double>(logit(0, j))));
        const double down = 1.0 / (1.0 + std::exp(-static_cast<double>(logit(0, m + j))));
        grad[static_cast<size_t>(j)][static_cast<size_t>(k)] = (up - down) / (2.0 * kStep);
      }
    }
    for (Eigen::Index j = 0; j < m; ++j) {
      const auto& v = grad[static_cast<size_t>(j)];
      const double position = v[0] * v[0] + v[1] * v[1];
      norms[static_cast<size_t>(start + j)] = static_cast<float>(std::sqrt(position + v[2] * v[2] + v[3] * v[3]));
      if (position_norms) (*position_norms)[static_cast<size_t>(start + j)] = static_cast<float>(std::sqrt(position));
    }
  }
  return norms;
}

}  // namespace

std::vector<float> classifier_state_gradient_norms(const models::SafetyClassifier& classifier, const float* state,
                                                   const float* latent, int64_t n,
                                                   std::vector<float>* position_norms) {
  models::SafetyClassifier copy = classifier;
  models::StateLatentNetwork& network = copy.network();
  if (network.state_input().map_general()) return difference_norms(network, state, latent, n, position_norms);
  nn::Mlp& net = network.net();
  const int d = network.latent();
  const int inputs = models::kStateDim + d;
  net.set_training(true);  // forward() keeps what backward() needs; the classifier has no dropout
  net.reserve(kChunk);
  nn::Matrix x(inputs, kChunk), dx(inputs, kChunk), dy(1, kChunk);
  const nn::Matrix& scale = network.state_input().normalizer().std;  // (4, 1): ∂x_norm/∂s = 1 / std
  std::vector<float> norms(static_cast<size_t>(n));
  if (position_norms) position_norms->assign(static_cast<size_t>(n), 0.0f);
  for (int64_t start = 0; start < n; start += kChunk) {
    const auto m = static_cast<Eigen::Index>(std::min<int64_t>(kChunk, n - start));
    const Eigen::Map<const nn::Matrix> s(state + 4 * start, 4, m);
    const Eigen::Map<const nn::Matrix> z(latent + d * start, d, m);
    network.make_input(x.leftCols(m), s, z);
    const nn::ConstMatrixRef logit = net.forward(x.leftCols(m));
    // dc/dlogit = c (1 − c) for c = σ(logit).
    for (Eigen::Index j = 0; j < m; ++j) {
      const float c = 1.0f / (1.0f + std::exp(-logit(0, j)));
      dy(0, j) = c * (1.0f - c);
    }
    net.backward(dx.leftCols(m), dy.leftCols(m));
    for (Eigen::Index j = 0; j < m; ++j) {
      double sum = 0, position = 0;
      for (int k = 0; k < models::kStateDim; ++k) {
        const double g = static_cast<double>(dx(k, j)) / scale(k, 0);
        sum += g * g;
        if (k < 2) position += g * g;
      }
      norms[static_cast<size_t>(start + j)] = static_cast<float>(std::sqrt(sum));
      if (position_norms) (*position_norms)[static_cast<size_t>(start + j)] = static_cast<float>(std::sqrt(position));
    }
  }
  return norms;
}

double quantile(std::vector<float> values, double q) {
  if (values.empty()) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(values.size())));
  const size_t index = rank == 0 ? 0 : rank - 1;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(index), values.end());
  return values[index];
}

GradientNormSummary summarize_norms(std::vector<float> norms) {
  GradientNormSummary s;
  s.samples = static_cast<int64_t>(norms.size());
  if (norms.empty()) return s;
  double sum = 0;
  for (float v : norms) sum += v;
  s.mean = sum / static_cast<double>(norms.size());
  s.max = *std::max_element(norms.begin(), norms.end());
  s.q999 = quantile(norms, 0.999);
  s.q99 = quantile(norms, 0.99);
  s.q95 = quantile(norms, 0.95);
  s.median = quantile(norms, 0.5);
  return s;
}

nlohmann::ordered_json to_json(const GradientNormSummary& s) {
  return {{"samples", s.samples}, {"max", s.max},       {"q999", s.q999}, {"q99", s.q99},
          {"q95", s.q95},         {"median", s.median}, {"mean", s.mean}};
}

}  // namespace slgp::calibration
