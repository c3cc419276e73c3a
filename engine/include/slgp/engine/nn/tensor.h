// Basic types of the neural-net core: float matrices laid out (features, batch)
// with one sample per column, references to blocks of them, and a named
// parameter with its gradient. No autograd, no device abstraction.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

namespace slgp::nn {

// Column-major float matrix; activations are (features, batch).
using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic>;
// A writable view of a matrix or of a block such as `buffer.leftCols(n)`.
using MatrixRef = Eigen::Ref<Matrix>;
// A read-only view; bind it to matrices or column blocks (other expressions
// would be copied into a temporary).
using ConstMatrixRef = Eigen::Ref<const Matrix>;

// A trainable tensor. `grad` has the shape of `value`; backward passes add to
// it and the training loop zeroes it after each optimiser step.
struct Parameter {
  std::string name;
  Matrix value;
  Matrix grad;
};

// Sets every parameter's gradient to zero (after an optimiser step).
inline void zero_grad(const std::vector<Parameter*>& parameters) {
  for (Parameter* parameter : parameters) parameter->grad.setZero();
}

}  // namespace slgp::nn
