// The dense-layer products for inputs that are mostly zeros (dense_kernels.h,
// sparse_input_forward / sparse_input_backward_weight): each sum over the
// non-zero inputs only, in the order the tiles use, so the same bits.
#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__AVX2__)
#include <immintrin.h>
#endif
#include <vector>

#include "slgp/engine/nn/dense_kernels.h"

namespace slgp::nn {
namespace {

// f(k, value) for the inputs k of a column whose value is not ±0, in order:
// eight at a time by one vector compare and the set bits of its mask (AVX2,
// the build's baseline), one at a time otherwise.
template <typename F>
inline void for_each_nonzero(const float* column, int inputs, F&& f) {
  int k = 0;
#if defined(__AVX2__)
  const __m256 zero = _mm256_setzero_ps();
  for (; k + 8 <= inputs; k += 8) {
    auto mask = static_cast<unsigned>(_mm256_movemask_ps(_mm256_cmp_ps(_mm256_loadu_ps(column + k), zero, _CMP_NEQ_UQ)));
    while (mask != 0) {
      const int i = __builtin_ctz(mask);
      f(k + i, column[k + i]);
      mask &= mask - 1;
    }
  }
#endif
  for (; k < inputs; ++k) {
    if (column[k] != 0.0f) f(k, column[k]);
  }
}

}  // namespace

void sparse_input_forward(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer) {
  const int outputs = layer.outputs;
  for (int64_t j = 0; j < n; ++j) {
    float* out = y.data + j * y.stride;
    const float* column = x.data + j * x.stride;
    for (int r = 0; r < outputs; ++r) out[r] = 0.0f;
    for_each_nonzero(column, layer.inputs, [&](int k, float value) {
      const float* w = layer.weight + static_cast<int64_t>(k) * outputs;
      for (int r = 0; r < outputs; ++r) out[r] = std::fma(w[r], value, out[r]);
    });
    for (int r = 0; r < outputs; ++r) out[r] += layer.bias[r];
  }
}

void sparse_input_backward_weight(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x,
                                  int64_t n) {
  // The non-zero entries in column order (one scan of x), then grouped by
  // input by a counting sort, which keeps each input's entries in column order.
  struct Entry {
    int64_t column;
    int input;
    float value;
  };
  std::vector<Entry> entries;
  entries.reserve(static_cast<size_t>(n) * 64);
  for (int64_t j = 0; j < n; ++j) {
    for_each_nonzero(x.data + j * x.stride, inputs, [&](int k, float value) { entries.push_back({j, k, value}); });
  }
  std::vector<int64_t> start(static_cast<size_t>(inputs) + 1, 0);
  for (const Entry& e : entries) ++start[static_cast<size_t>(e.input) + 1];
  for (int k = 0; k < inputs; ++k) start[static_cast<size_t>(k) + 1] += start[static_cast<size_t>(k)];
  std::vector<int64_t> next(start.begin(), start.end() - 1), entry_column(entries.size());
  std::vector<float> entry_value(entries.size());
  for (const Entry& e : entries) {
    const auto at = static_cast<size_t>(next[static_cast<size_t>(e.input)]++);
    entry_column[at] = e.column;
    entry_value[at] = e.value;
  }
  std::vector<float> sum(static_cast<size_t>(outputs));
  for (int k = 0; k < inputs; ++k) {
    const int64_t first = start[static_cast<size_t>(k)], last = start[static_cast<size_t>(k) + 1];
    if (first == last) continue;  // dW + (a sum of zeros, +0) is dW: gradients are never −0
    for (float& s : sum) s = 0.0f;
    for (int64_t e = first; e < last; ++e) {
      const float* d = dy.data + entry_column[static_cast<size_t>(e)] * dy.stride;
      const float value = entry_value[static_cast<size_t>(e)];
      for (int r = 0; r < outputs; ++r) sum[static_cast<size_t>(r)] = std::fma(d[r], value, sum[static_cast<size_t>(r)]);
    }
    float* grad = weight_grad + static_cast<int64_t>(k) * outputs;
    for (int r = 0; r < outputs; ++r) grad[r] += sum[static_cast<size_t>(r)];
  }
}

}  // namespace slgp::nn
