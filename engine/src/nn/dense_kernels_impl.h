// The dense-layer kernels of dense_kernels.h, written once over a vector type
// V and included by each instruction set's file (dense_kernels_avx512.cpp,
// _avx2.cpp, _generic.cpp) inside its own namespace, compiled with that set's
// flags. Everything here has internal linkage, so no function compiled for
// one set can stand in for another's at link time.
//
// V provides: Reg, kWidth (lanes), kAccumulators (registers a tile may keep),
// kBigTile (vectors of rows in the main tile), kDotColumns (columns a
// small-output layer finishes at once), column_sums (their 16-lane sums in
// halving order), zero, load, store, broadcast,
// fma, add, sub, mul, max, set1, load_first / store_first (the first `count`
// lanes, count < kWidth; nothing read or written past them) and halving_sum16
// (16 lanes held in 16 / kWidth registers, summed as the header says).
//
// Not a header of the library: include it only from those three files, after
// <cmath> and dense_kernels_isa.h.

namespace {

using Reg = typename V::Reg;
constexpr int kWidth = V::kWidth;
constexpr int kLaneRegs = 16 / kWidth;  // registers holding the 16 summation lanes
constexpr int kColumnBlock = 48;        // columns a layer runs over while its input block stays in L1
constexpr int kDotOutputs = 16;         // layers with fewer outputs take dot_forward
constexpr float kNormEpsilon = 1e-5f;   // LayerNorm::kEpsilon

// Columns of a tile with `vectors` vectors of rows.
template <int kVectors>
constexpr int kTileColumns = V::kAccumulators / kVectors;

// What a tile does with its sums before storing them.
enum class Epilogue {
  bias,        // c = acc + b
  bias_relu,   // c = max(acc + b, 0)
  store,       // c = acc
  accumulate,  // c = c + acc
};

// The product a tile reads: C (rows, columns) from A (rows, depth),
// column-major with leading dimension lda (a vector of rows is contiguous),
// and B (depth, columns): element (p, j) at b[j * ldb + p], or at
// b[p * ldb + j] when kTransposedB (x^T for a weight gradient).
struct Product {
  const float* a;
  int64_t lda;
  const float* b;
  int64_t ldb;
  int depth;
  const float* bias;  // (rows), for Epilogue::bias and bias_relu
};

// C tile (kVectors·kWidth rows, kColumns) at c (leading dimension ldc), the
// last vector only its first last_rows lanes when kMaskLast: each element
// from 0 by one FMA per term in depth order, then the epilogue.
template <int kVectors, int kColumns, bool kMaskLast, Epilogue kEpilogue, bool kTransposedB>
inline void tile(float* c, int64_t ldc, const Product& p, int last_rows) {
  Reg acc[kVectors][kColumns];
#pragma GCC unroll 32
  for (int m = 0; m < kVectors; ++m) {
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) acc[m][j] = V::zero();
  }
  for (int k = 0; k < p.depth; ++k) {
    const float* ak = p.a + k * p.lda;
    Reg av[kVectors];
#pragma GCC unroll 32
    for (int m = 0; m < kVectors; ++m) {
      av[m] = (kMaskLast && m == kVectors - 1) ? V::load_first(ak + m * kWidth, last_rows) : V::load(ak + m * kWidth);
    }
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) {
      const Reg bk = V::broadcast(kTransposedB ? p.b + k * p.ldb + j : p.b + j * p.ldb + k);
#pragma GCC unroll 32
      for (int m = 0; m < kVectors; ++m) acc[m][j] = V::fma(av[m], bk, acc[m][j]);
    }
  }
#pragma GCC unroll 32
  for (int m = 0; m < kVectors; ++m) {
    const bool partial = kMaskLast && m == kVectors - 1;
    Reg b = V::zero();
    if constexpr (kEpilogue == Epilogue::bias || kEpilogue == Epilogue::bias_relu) {
      b = partial ? V::load_first(p.bias + m * kWidth, last_rows) : V::load(p.bias + m * kWidth);
    }
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) {
      float* out = c + j * ldc + m * kWidth;
      Reg value = acc[m][j];
      if constexpr (kEpilogue == Epilogue::bias || kEpilogue == Epilogue::bias_relu) value = V::add(value, b);
      if constexpr (kEpilogue == Epilogue::bias_relu) value = V::max(value, V::zero());
      if constexpr (kEpilogue == Epilogue::accumulate) {
        value = V::add(partial ? V::load_first(out, last_rows) : V::load(out), value);
      }
      if (partial) {
        V::store_first(out, value, last_rows);
      } else {
        V::store(out, value);
      }
    }
  }
}

// A tile of `columns` < kTileColumns columns: the instance with that many.
template <int kVectors, bool kMaskLast, Epilogue kEpilogue, bool kTransposedB, int kColumns = 1>
inline void narrow_tile(int columns, float* c, int64_t ldc, const Product& p, int last_rows) {
  if constexpr (kColumns < kTileColumns<kVectors>) {
    if (columns == kColumns) return tile<kVectors, kColumns, kMaskLast, kEpilogue, kTransposedB>(c, ldc, p, last_rows);
    narrow_tile<kVectors, kMaskLast, kEpilogue, kTransposedB, kColumns + 1>(columns, c, ldc, p, last_rows);
  }
}

// Rows [row, row + kVectors·kWidth) of C (the last vector `last_rows` lanes
// when kMaskLast), columns [0, n).
template <int kVectors, bool kMaskLast, Epilogue kEpilogue, bool kTransposedB>
void row_panel(float* c, int64_t ldc, int64_t n, const Product& whole, int row, int last_rows) {
  constexpr int kColumns = kTileColumns<kVectors>;
  Product p = whole;
  p.a += row;
  if (p.bias != nullptr) p.bias += row;
  const float* b = whole.b;
  const auto at = [&](int64_t j) {
    p.b = kTransposedB ? b + j : b + j * whole.ldb;
    return c + row + j * ldc;
  };
  int64_t j = 0;
  for (; j + kColumns <= n; j += kColumns) {
    float* out = at(j);
    tile<kVectors, kColumns, kMaskLast, kEpilogue, kTransposedB>(out, ldc, p, last_rows);
  }
  if (j < n) {
    float* out = at(j);
    narrow_tile<kVectors, kMaskLast, kEpilogue, kTransposedB>(static_cast<int>(n - j), out, ldc, p, last_rows);
  }
}

// C (rows, n) through the tiles: the big panels, then single vectors, then a masked one.
template <Epilogue kEpilogue, bool kTransposedB>
void tiled_product(float* c, int64_t ldc, int rows, int64_t n, const Product& p) {
  constexpr int kBig = V::kBigTile;
  int row = 0;
  for (; row + kBig * kWidth <= rows; row += kBig * kWidth) {
    row_panel<kBig, false, kEpilogue, kTransposedB>(c, ldc, n, p, row, kWidth);
  }
  for (; row + kWidth <= rows; row += kWidth) row_panel<1, false, kEpilogue, kTransposedB>(c, ldc, n, p, row, kWidth);
  if constexpr (kWidth > 1) {
    if (row < rows) row_panel<1, true, kEpilogue, kTransposedB>(c, ldc, n, p, row, rows - row);
  }
}

// kColumns columns of n floats each (column g at x + g * ld) normalised in
// place: max?(gain · (x − mean) · inv_std + bias, 0). The columns run side by
// side so that their reductions overlap; each column's sums are its own: its
// floats in 16 lanes (lane l: floats l, l + 16, ...; kLaneRegs registers), the
// lanes by halving_sum16, then the floats past the last whole 16 in order.
// Plain register arrays with every loop over them unrolled, so that none of
// them is kept on the stack.
template <int kColumns, bool kRelu>
inline void normalize_columns(float* x, int64_t ld, int n, const float* gain, const float* bias) {
  const int whole = n / 16 * 16;
  Reg lanes[kColumns][kLaneRegs];
  float mean[kColumns], inverse_std[kColumns];
#pragma GCC unroll 16
  for (int g = 0; g < kColumns; ++g) {
#pragma GCC unroll 16
    for (int r = 0; r < kLaneRegs; ++r) lanes[g][r] = V::zero();
  }
  for (int i = 0; i < whole; i += 16) {
#pragma GCC unroll 16
    for (int g = 0; g < kColumns; ++g) {
#pragma GCC unroll 16
      for (int r = 0; r < kLaneRegs; ++r) lanes[g][r] = V::add(lanes[g][r], V::load(x + g * ld + i + r * kWidth));
    }
  }
  Reg m[kColumns];
#pragma GCC unroll 16
  for (int g = 0; g < kColumns; ++g) {
    float total = V::halving_sum16(lanes[g]);
    for (int i = whole; i < n; ++i) total += x[g * ld + i];
    mean[g] = total / static_cast<float>(n);
    m[g] = V::set1(mean[g]);
#pragma GCC unroll 16
    for (int r = 0; r < kLaneRegs; ++r) lanes[g][r] = V::zero();
  }
  for (int i = 0; i < whole; i += 16) {
#pragma GCC unroll 16
    for (int g = 0; g < kColumns; ++g) {
#pragma GCC unroll 16
      for (int r = 0; r < kLaneRegs; ++r) {
        const Reg d = V::sub(V::load(x + g * ld + i + r * kWidth), m[g]);
        lanes[g][r] = V::fma(d, d, lanes[g][r]);
      }
    }
  }
  Reg s[kColumns];
#pragma GCC unroll 16
  for (int g = 0; g < kColumns; ++g) {
    float total = V::halving_sum16(lanes[g]);
    const float* column = x + g * ld;
    for (int i = whole; i < n; ++i) total = std::fma(column[i] - mean[g], column[i] - mean[g], total);
    inverse_std[g] = 1.0f / std::sqrt(total / static_cast<float>(n) + kNormEpsilon);
    s[g] = V::set1(inverse_std[g]);
  }
  // Rows outer, columns inner: each vector of gain and bias loaded once for
  // the kColumns columns (the stores could alias them, so a column-outer loop
  // reloads them for every column).
  const int vectors = n / kWidth * kWidth;
  for (int i = 0; i < vectors; i += kWidth) {
    const Reg gi = V::load(gain + i), bi = V::load(bias + i);
#pragma GCC unroll 16
    for (int g = 0; g < kColumns; ++g) {
      float* column = x + g * ld;
      Reg out = V::fma(gi, V::mul(V::sub(V::load(column + i), m[g]), s[g]), bi);
      if constexpr (kRelu) out = V::max(out, V::zero());
      V::store(column + i, out);
    }
  }
#pragma GCC unroll 16
  for (int g = 0; g < kColumns; ++g) {
    float* column = x + g * ld;
    for (int i = vectors; i < n; ++i) {
      const float out = std::fma(gain[i], (column[i] - mean[g]) * inverse_std[g], bias[i]);
      column[i] = kRelu ? (out > 0.0f ? out : 0.0f) : out;
    }
  }
}

// Every column of y (n columns of `rows`) normalised in place, 8 at a time.
template <bool kRelu>
void normalize_block(float* y, int64_t ldy, int64_t n, int rows, const float* gain, const float* bias) {
  constexpr int kGroup = 8;
  int64_t j = 0;
  for (; j + kGroup <= n; j += kGroup) normalize_columns<kGroup, kRelu>(y + j * ldy, ldy, rows, gain, bias);
  for (; j < n; ++j) normalize_columns<1, kRelu>(y + j * ldy, ldy, rows, gain, bias);
}

// Columns [0, kColumns) of a layer with fewer than kDotOutputs outputs: wt is
// W transposed (output r's inputs contiguous at wt + r * inputs). Per output,
// the kColumns columns accumulate side by side (x stays in L1 across the
// outputs); V::column_sums finishes kDotColumns of them at once, in the same
// halving order as halving_sum16 on each.
template <int kColumns>
inline void dot_columns(float* y, int64_t ldy, const float* x, int64_t ldx, const float* wt, int inputs,
                        int outputs, const float* bias, bool relu) {
  const int whole = inputs / 16 * 16;
  for (int r = 0; r < outputs; ++r) {
    const float* w = wt + static_cast<int64_t>(r) * inputs;
    Reg acc[kColumns * kLaneRegs];
    for (Reg& a : acc) a = V::zero();
    for (int i = 0; i < whole; i += 16) {
#pragma GCC unroll 16
      for (int l = 0; l < kLaneRegs; ++l) {
        const Reg wv = V::load(w + i + l * kWidth);
#pragma GCC unroll 16
        for (int g = 0; g < kColumns; ++g) {
          acc[g * kLaneRegs + l] = V::fma(wv, V::load(x + g * ldx + i + l * kWidth), acc[g * kLaneRegs + l]);
        }
      }
    }
    float totals[kColumns];
    if constexpr (kColumns == V::kDotColumns) {
      V::column_sums(acc, totals);
    } else {
      for (int g = 0; g < kColumns; ++g) totals[g] = V::halving_sum16(acc + g * kLaneRegs);
    }
    for (int g = 0; g < kColumns; ++g) {
      const float* column = x + g * ldx;
      float total = totals[g];
      for (int i = whole; i < inputs; ++i) total = std::fma(w[i], column[i], total);
      const float out = total + bias[r];
      y[g * ldy + r] = relu ? (out > 0.0f ? out : 0.0f) : out;
    }
  }
}

constexpr int kStackTranspose = 8192;  // floats of W^T kept on the stack (32 KiB)

// The transposed weights of a call's small-output layers, made once per call
// on the caller's stack: layers that do not fit leave theirs null.
struct TransposedWeights {
  float buffer[kStackTranspose];
  int used = 0;

  // W^T of the layer (output r's inputs contiguous), or null.
  const float* add(const DenseLayerView& layer) {
    const int64_t size = static_cast<int64_t>(layer.outputs) * layer.inputs;
    if (layer.outputs >= kDotOutputs || size > kStackTranspose - used) return nullptr;
    float* out = buffer + used;
    for (int r = 0; r < layer.outputs; ++r) {
      for (int k = 0; k < layer.inputs; ++k) {
        out[r * layer.inputs + k] = layer.weight[static_cast<int64_t>(k) * layer.outputs + r];
      }
    }
    used += static_cast<int>(size);
    return out;
  }
};

// dot_columns' order for one output, scalar, reading W in place: for a layer
// whose W^T did not fit on the stack.
float strided_dot(const float* w, int64_t stride, const float* x, int inputs) {
  float lanes[16] = {};
  const int whole = inputs / 16 * 16;
  for (int i = 0; i < whole; ++i) lanes[i % 16] = std::fma(w[i * stride], x[i], lanes[i % 16]);
  for (int width = 8; width >= 1; width /= 2) {
    for (int l = 0; l < width; ++l) lanes[l] += lanes[l + width];
  }
  float total = lanes[0];
  for (int i = whole; i < inputs; ++i) total = std::fma(w[i * stride], x[i], total);
  return total;
}

void dot_forward(float* y, int64_t ldy, const float* x, int64_t ldx, int64_t n, const DenseLayerView& layer,
                 const float* transposed, bool relu) {
  const int outputs = layer.outputs, inputs = layer.inputs;
  if (transposed == nullptr) {
    for (int64_t j = 0; j < n; ++j) {
      for (int r = 0; r < outputs; ++r) {
        const float out = strided_dot(layer.weight + r, outputs, x + j * ldx, inputs) + layer.bias[r];
        y[j * ldy + r] = relu ? (out > 0.0f ? out : 0.0f) : out;
      }
    }
    return;
  }
  constexpr int kColumns = V::kDotColumns;
  int64_t j = 0;
  for (; j + kColumns <= n; j += kColumns) {
    dot_columns<kColumns>(y + j * ldy, ldy, x + j * ldx, ldx, transposed, inputs, outputs, layer.bias, relu);
  }
  for (; j < n; ++j) dot_columns<1>(y + j * ldy, ldy, x + j * ldx, ldx, transposed, inputs, outputs, layer.bias, relu);
}

// W x + b as a Product: A = W, B = x.
Product forward_product(const DenseLayerView& layer, const float* x, int64_t ldx) {
  return {layer.weight, layer.outputs, x, ldx, layer.inputs, layer.bias};
}

// One layer over a block of columns; the output is complete when it returns.
// `transposed`: the layer's W^T when it has fewer than kDotOutputs outputs.
void layer_block(float* y, int64_t ldy, const float* x, int64_t ldx, int64_t n, const DenseLayerView& layer,
                 const float* transposed) {
  const bool norm = layer.norm_gain != nullptr;
  if (layer.outputs < kDotOutputs) {
    dot_forward(y, ldy, x, ldx, n, layer, transposed, layer.relu && !norm);
  } else if (layer.relu && !norm) {
    tiled_product<Epilogue::bias_relu, false>(y, ldy, layer.outputs, n, forward_product(layer, x, ldx));
  } else {
    tiled_product<Epilogue::bias, false>(y, ldy, layer.outputs, n, forward_product(layer, x, ldx));
  }
  if (!norm) return;
  if (layer.relu) {
    normalize_block<true>(y, ldy, n, layer.outputs, layer.norm_gain, layer.norm_bias);
  } else {
    normalize_block<false>(y, ldy, n, layer.outputs, layer.norm_gain, layer.norm_bias);
  }
}

void forward(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer) {
  TransposedWeights small;
  const float* transposed = small.add(layer);
  for (int64_t j = 0; j < n; j += kColumnBlock) {
    const int64_t columns = n - j < kColumnBlock ? n - j : kColumnBlock;
    layer_block(y.data + j * y.stride, y.stride, x.data + j * x.stride, x.stride, columns, layer, transposed);
  }
}

// The widest output of all layers but the last.
int widest_hidden(const DenseLayerView* layers, int64_t count) {
  int widest = 0;
  for (int64_t i = 0; i + 1 < count; ++i) widest = layers[i].outputs > widest ? layers[i].outputs : widest;
  return widest;
}

int64_t chain_scratch(const DenseLayerView* layers, int64_t count) {
  return 2 * static_cast<int64_t>(widest_hidden(layers, count)) * kColumnBlock;
}

constexpr int kChainMax = 66;  // Linear layers of the deepest Mlp (64 hidden layers + 1), with room

// The layers depth-first over blocks of columns, each block's activations
// alternating between the two halves of `scratch`: run(i, out, out_stride,
// in, in_stride, columns, transposed) computes layer i of one block, with its
// W^T when it is a small-output layer that fit on the stack.
template <typename RunLayer>
void chain_blocks(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, int64_t count, float* scratch,
                  RunLayer&& run) {
  TransposedWeights small;
  const float* transposed[kChainMax];
  for (int64_t i = 0; i < count; ++i) transposed[i] = i < kChainMax ? small.add(layers[i]) : nullptr;
  float* buffers[2] = {scratch, scratch + static_cast<int64_t>(widest_hidden(layers, count)) * kColumnBlock};
  for (int64_t j = 0; j < n; j += kColumnBlock) {
    const int64_t columns = n - j < kColumnBlock ? n - j : kColumnBlock;
    const float* in = x.data + j * x.stride;
    int64_t in_stride = x.stride;
    for (int64_t i = 0; i < count; ++i) {
      const bool last = i + 1 == count;
      float* out = last ? y.data + j * y.stride : buffers[i % 2];
      const int64_t out_stride = last ? y.stride : layers[i].outputs;
      run(i, out, out_stride, in, in_stride, columns, i < kChainMax ? transposed[i] : nullptr);
      in = out;
      in_stride = out_stride;
    }
  }
}

void chain_forward(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, int64_t count, float* scratch) {
  chain_blocks(y, x, n, layers, count, scratch,
               [&](int64_t i, float* out, int64_t out_stride, const float* in, int64_t in_stride, int64_t columns,
                   const float* transposed) {
                 layer_block(out, out_stride, in, in_stride, columns, layers[i], transposed);
               });
}

// dx (inputs, n) = W^T dy: W transposed into `transposed` (inputs × outputs),
// then the tiles over blocks of columns, each element from 0 in output order.
void backward_input(Block dx, const float* weight, int outputs, int inputs, ConstBlock dy, int64_t n,
                    float* transposed) {
  for (int m = 0; m < outputs; ++m) {
    for (int k = 0; k < inputs; ++k) transposed[k + static_cast<int64_t>(m) * inputs] = weight[m + static_cast<int64_t>(k) * outputs];
  }
  for (int64_t j = 0; j < n; j += kColumnBlock) {
    const int64_t columns = n - j < kColumnBlock ? n - j : kColumnBlock;
    const Product p{transposed, inputs, dy.data + j * dy.stride, dy.stride, outputs, nullptr};
    tiled_product<Epilogue::store, false>(dx.data + j * dx.stride, dx.stride, inputs, columns, p);
  }
}

// dW (outputs, inputs) += dy x^T: each element's sum over the n columns from 0
// in column order, then added to dW.
void backward_weight(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x, int64_t n) {
  const Product p{dy.data, dy.stride, x.data, x.stride, static_cast<int>(n), nullptr};
  tiled_product<Epilogue::accumulate, true>(weight_grad, outputs, outputs, inputs, p);
}

}  // namespace