// Training losses. Each returns the scalar loss and WRITES (does not add) its
// gradient with respect to its inputs, already scaled for the mean, so the
// gradient can go straight into a network's backward. Reductions follow
// PyTorch's reduction='mean'. Sums run in double; inputs and gradients are float.
#pragma once

#include "slgp/engine/nn/tensor.h"

namespace slgp::nn {

// mean((prediction - target)^2) over all d * n elements (torch.nn.MSELoss).
// grad (d, n) = 2 (prediction - target) / (d n). prediction, target: (d, n).
float mse_loss(MatrixRef grad, const ConstMatrixRef& prediction, const ConstMatrixRef& target);

// Binary cross-entropy on logits with a weight per class:
//   loss = mean over elements of w(t) * (max(z, 0) - z t + log(1 + exp(-|z|)))
// with w = weight_positive for target 1 and weight_negative for target 0 (a
// soft target t in (0, 1) gets w = weight_negative + t (weight_positive -
// weight_negative)). The mean divides by the number of elements (N for logits
// of shape (1, N)), not by the sum of the weights, exactly as
// torch.nn.BCEWithLogitsLoss(weight=w, reduction='mean').
// grad = w (sigmoid(z) - t) / (d n). logits, target: (d, n).
float weighted_bce_with_logits_loss(MatrixRef grad, const ConstMatrixRef& logits, const ConstMatrixRef& target,
                                    float weight_positive, float weight_negative);

// KL(N(mean, exp(logvar)) || N(0, I)): mean over the n columns of
// sum over the d rows of -0.5 (1 + logvar - mean^2 - exp(logvar)).
// grad_mean = mean / n, grad_logvar = 0.5 (exp(logvar) - 1) / n; all (d, n).
float gaussian_kl_loss(MatrixRef grad_mean, MatrixRef grad_logvar, const ConstMatrixRef& mean,
                       const ConstMatrixRef& logvar);

}  // namespace slgp::nn
