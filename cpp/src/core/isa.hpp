// The instruction sets the packs' kernels are compiled for (batch.cpp's lanes, plant.cpp's
// states stepped together), chosen at run time so that the wheel and the vehicle build
// stay portable: each kernel is compiled for the baseline and with the target attributes
// "avx2" and "avx512f". Private to the core.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define TTURT_PACKS_X86 1
#define TTURT_TARGET_AVX512 __attribute__((target("avx512f")))
#define TTURT_TARGET_AVX2 __attribute__((target("avx2")))
#endif

namespace tturt::detail {

enum class Isa { kBase, kAvx2, kAvx512 };

/// The widest set this CPU has, detected once.
inline Isa DetectIsa() {
#ifdef TTURT_PACKS_X86
  static const Isa isa = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f")) return Isa::kAvx512;
    if (__builtin_cpu_supports("avx2")) return Isa::kAvx2;
    return Isa::kBase;
  }();
  return isa;
#else
  return Isa::kBase;
#endif
}

}  // namespace tturt::detail
