// What this CPU can run, read once, and which instruction set the hand-written
// kernels (dense_kernels.h) use. The program is compiled for a portable
// baseline (x86-64-v3: AVX2 and FMA); the kernels exist once per instruction
// set and are chosen here at run time, so one binary runs on AVX2-only and on
// AVX-512 machines. SLGP_KERNELS=generic|avx2|avx512 picks one by hand (tests,
// benchmarks); asking for one the CPU lacks is an error, not a crash.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace slgp::nn {

enum class KernelIsa {
  generic,  // portable C++ (std::fma): the reference every other path matches bit for bit
  avx2,     // AVX2 + FMA, 8 lanes
  avx512,   // AVX-512 F/BW/DQ/VL, 16 lanes
};

struct CpuFeatures {
  bool avx2_fma = false;     // AVX2 and FMA3
  bool avx512 = false;       // AVX-512 F, BW, DQ and VL, with the OS saving the registers
  bool avx512_bf16 = false;  // AVX512-BF16 (vdpbf16ps), on top of avx512
};

// Read from cpuid/xgetbv once (no allocation: the kernels ask on their first call).
const CpuFeatures& cpu_features();
// The CPU's brand string, for benchmark and result headers.
const std::string& cpu_model();

std::string_view kernel_isa_name(KernelIsa isa);
// The instruction sets this CPU runs, generic first.
std::vector<KernelIsa> supported_kernel_isas();
// The best supported set, or SLGP_KERNELS when it is set. Throws slgp::Error
// for an unknown name or a set this CPU lacks.
KernelIsa default_kernel_isa();
// The set the kernels use now: default_kernel_isa() until set_kernel_isa().
KernelIsa kernel_isa();
// For tests and benchmarks comparing the paths in one process. Throws
// slgp::Error when the CPU lacks the set. Not thread-safe against running kernels.
void set_kernel_isa(KernelIsa isa);

// One line for headers: "AMD EPYC (AVX-512, BF16); kernels: avx512".
std::string cpu_summary();

}  // namespace slgp::nn
