// cpuid and xgetbv, read once; the kernel instruction set chosen from them or
// from SLGP_KERNELS.
#include "slgp/engine/nn/cpu_features.h"

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include <fmt/format.h>

#include "slgp/engine/error.h"

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#define SLGP_X86 1
#endif

namespace slgp::nn {
namespace {

#if defined(SLGP_X86)
uint64_t xgetbv0() {
  uint32_t eax = 0, edx = 0;
  __asm__ volatile("xgetbv" : "=a"(eax), "=d"(edx) : "c"(0));
  return (static_cast<uint64_t>(edx) << 32) | eax;
}

std::string brand_string() {
  unsigned int highest = __get_cpuid_max(0x80000000u, nullptr);
  if (highest < 0x80000004u) return "unknown CPU";
  char brand[49] = {};
  for (unsigned int leaf = 0; leaf < 3; ++leaf) {
    unsigned int regs[4];
    __get_cpuid(0x80000002u + leaf, &regs[0], &regs[1], &regs[2], &regs[3]);
    std::memcpy(brand + 16 * leaf, regs, 16);
  }
  std::string text(brand);
  const auto first = text.find_first_not_of(' ');
  const auto last = text.find_last_not_of(' ');
  return first == std::string::npos ? "unknown CPU" : text.substr(first, last - first + 1);
}

CpuFeatures read_features() {
  CpuFeatures f;
  unsigned int a, b, c, d;
  if (!__get_cpuid(1, &a, &b, &c, &d)) return f;
  const bool osxsave = (c & bit_OSXSAVE) != 0, fma = (c & bit_FMA) != 0, avx = (c & bit_AVX) != 0;
  if (!osxsave || !avx) return f;
  const uint64_t xcr0 = xgetbv0();
  const bool ymm_saved = (xcr0 & 0x6) == 0x6, zmm_saved = (xcr0 & 0xe6) == 0xe6;
  if (!__get_cpuid_count(7, 0, &a, &b, &c, &d)) return f;
  f.avx2_fma = ymm_saved && fma && (b & bit_AVX2) != 0;
  f.avx512 = f.avx2_fma && zmm_saved && (b & bit_AVX512F) && (b & bit_AVX512BW) && (b & bit_AVX512DQ) &&
             (b & bit_AVX512VL);
  unsigned int a1 = 0, b1 = 0, c1 = 0, d1 = 0;
  if (f.avx512 && __get_cpuid_count(7, 1, &a1, &b1, &c1, &d1)) f.avx512_bf16 = (a1 & (1u << 5)) != 0;
  return f;
}
#else
CpuFeatures read_features() { return CpuFeatures{}; }
std::string brand_string() { return "non-x86 CPU"; }
#endif

bool supported(const CpuFeatures& f, KernelIsa isa) {
  switch (isa) {
    case KernelIsa::generic: return true;
    case KernelIsa::avx2: return f.avx2_fma;
    case KernelIsa::avx512: return f.avx512;
  }
  return false;
}

KernelIsa best_supported() {
  const CpuFeatures& f = cpu_features();
  return f.avx512 ? KernelIsa::avx512 : (f.avx2_fma ? KernelIsa::avx2 : KernelIsa::generic);
}

std::atomic<int>& chosen() {
  static std::atomic<int> isa{static_cast<int>(default_kernel_isa())};
  return isa;
}

}  // namespace

const CpuFeatures& cpu_features() {
  static const CpuFeatures features = read_features();
  return features;
}

const std::string& cpu_model() {
  static const std::string model = brand_string();
  return model;
}

std::string_view kernel_isa_name(KernelIsa isa) {
  switch (isa) {
    case KernelIsa::generic: return "generic";
    case KernelIsa::avx2: return "avx2";
    case KernelIsa::avx512: return "avx512";
  }
  return "unknown";
}

std::vector<KernelIsa> supported_kernel_isas() {
  std::vector<KernelIsa> result;
  for (KernelIsa isa : {KernelIsa::generic, KernelIsa::avx2, KernelIsa::avx512}) {
    if (supported(cpu_features(), isa)) result.push_back(isa);
  }
  return result;
}

KernelIsa default_kernel_isa() {
  const char* requested = std::getenv("SLGP_KERNELS");
  if (requested == nullptr || *requested == '\0') return best_supported();
  for (KernelIsa isa : {KernelIsa::generic, KernelIsa::avx2, KernelIsa::avx512}) {
    if (kernel_isa_name(isa) != requested) continue;
    if (!supported(cpu_features(), isa)) {
      throw Error(fmt::format("SLGP_KERNELS={}: this CPU ({}) cannot run {} kernels: unset SLGP_KERNELS, or pick "
                              "one of generic, avx2{}",
                              requested, cpu_model(), requested, cpu_features().avx512 ? ", avx512" : ""));
    }
    return isa;
  }
  throw Error(fmt::format("SLGP_KERNELS={}: unknown kernel set: use generic, avx2 or avx512, or unset it", requested));
}

KernelIsa kernel_isa() { return static_cast<KernelIsa>(chosen().load(std::memory_order_relaxed)); }

void set_kernel_isa(KernelIsa isa) {
  if (!supported(cpu_features(), isa)) {
    throw Error(fmt::format("this CPU ({}) cannot run {} kernels", cpu_model(), kernel_isa_name(isa)));
  }
  chosen().store(static_cast<int>(isa), std::memory_order_relaxed);
}

std::string cpu_summary() {
  const CpuFeatures& f = cpu_features();
  const char* vector = f.avx512 ? (f.avx512_bf16 ? "AVX-512, BF16" : "AVX-512") : (f.avx2_fma ? "AVX2" : "no AVX2");
  return fmt::format("{} ({}); kernels: {}", cpu_model(), vector, kernel_isa_name(kernel_isa()));
}

}  // namespace slgp::nn
