// An estimate of L_c, the Lipschitz constant of the safety classifier
// c(s, z) with respect to the state (paper Theorem 5.5): the Euclidean norm of
// the analytic gradient ∇_s c(s, z) in state units (x, y in cells; vx, vy in
// cells/s), back-propagated through the MLP and the input normaliser, at
// given (s, z) pairs. A classifier on map-general features (bound to its map)
// is differentiated by central differences through the features instead. The maximum over data is a lower estimate of the true
// (global) constant; high quantiles describe the typical local slope.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/models/safety_classifier.h"

namespace slgp::calibration {

// norms[i] = ‖∇_s c(s_i, z_i)‖₂ (all 4 state dims); with `position_norms`
// also ‖∇_(x,y) c‖₂. s (4, n) and z (latent, n) column-major. The classifier
// is copied: its gradient buffers are not touched.
std::vector<float> classifier_state_gradient_norms(const models::SafetyClassifier& classifier, const float* state,
                                                   const float* latent, int64_t n,
                                                   std::vector<float>* position_norms = nullptr);

struct GradientNormSummary {
  int64_t samples = 0;
  double max = 0, q999 = 0, q99 = 0, q95 = 0, median = 0, mean = 0;
};
GradientNormSummary summarize_norms(std::vector<float> norms);
nlohmann::ordered_json to_json(const GradientNormSummary& summary);

// The q-quantile (0 ≤ q ≤ 1, nearest rank on the sorted values) of `values`;
// 0 for an empty vector.
double quantile(std::vector<float> values, double q);

}  // namespace slgp::calibration
