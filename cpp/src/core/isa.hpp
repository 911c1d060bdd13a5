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

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace tturt::detail {

enum class Isa { kBase, kAvx2, kAvx512 };

/// Each set's name, by Isa (the one name table: _core.batch_instruction_set and
/// TTURT_MAX_ISA read it).
inline const char* IsaName(Isa isa) {
  constexpr const char* kNames[] = {"sse2", "avx2", "avx512f"};
  return kNames[static_cast<int>(isa)];
}

/// The set named by the environment variable TTURT_MAX_ISA (sse2, avx2 or avx512f), which
/// caps the detected one, so that the narrower kernels can be run and checked on a wider
/// CPU; `widest` without it. A set wider than the CPU's is capped at the CPU's. Throws
/// std::invalid_argument naming the variable for any other value.
inline Isa CappedIsa(Isa widest) {
  const char* cap = std::getenv("TTURT_MAX_ISA");
  if (cap == nullptr || *cap == '\0') return widest;
  for (Isa isa : {Isa::kBase, Isa::kAvx2, Isa::kAvx512})
    if (std::string(cap) == IsaName(isa)) return isa < widest ? isa : widest;
  throw std::invalid_argument(std::string("TTURT_MAX_ISA: must be sse2, avx2 or avx512f (or unset), got '") +
                              std::string(cap).substr(0, 40) + "'");
}

/// The widest set this CPU has, capped by TTURT_MAX_ISA, detected once.
inline Isa DetectIsa() {
#ifdef TTURT_PACKS_X86
  static const Isa isa = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f")) return CappedIsa(Isa::kAvx512);
    if (__builtin_cpu_supports("avx2")) return CappedIsa(Isa::kAvx2);
    return CappedIsa(Isa::kBase);
  }();
  return isa;
#else
  static const Isa isa = CappedIsa(Isa::kBase);
  return isa;
#endif
}

}  // namespace tturt::detail
