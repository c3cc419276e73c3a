// One core's floating-point peak, measured in the benchmark's own run: a loop
// of independent fused multiply-adds (FP32: _mm512_fmadd_ps, or _mm256 on an
// AVX2-only CPU) and of bf16 dot products (_mm512_dpbf16_ps, on AVX512-BF16),
// enough chains to hide their latency. Kernels report their GFLOP/s as a share
// of these, so a figure says how far it is from what the core can do.
#pragma once

namespace slgp::bench {

struct FmaPeak {
  double fp32_gflops = 0;  // the widest FMA this CPU has
  double bf16_gflops = 0;  // 0 without AVX512-BF16
  const char* fp32_instruction = "";
};

// Measured once per process (about 0.6 s), then cached.
const FmaPeak& fma_peak();

// Adds "peak%" (GFLOP/s over the FP32 peak) and "GFLOP/s" counters to a benchmark.
}  // namespace slgp::bench
