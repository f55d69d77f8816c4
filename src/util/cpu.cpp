#include "util/cpu.hpp"

#if defined(__x86_64__)
#include <cpuid.h>
#endif

namespace critter::detail {

namespace {

CpuFeatures look_up() {
  CpuFeatures f;
#if defined(__x86_64__)
  // A static initializer may run before the one that fills __builtin_cpu_supports's table.
  __builtin_cpu_init();
  f.popcnt = __builtin_cpu_supports("popcnt");
  f.bmi = __builtin_cpu_supports("bmi");
  f.bmi2 = __builtin_cpu_supports("bmi2");
  // (Neither compiler's builtin knows lzcnt: CPUID leaf 0x80000001 gives it, ECX bit 5.)
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  f.lzcnt = __get_cpuid(0x80000001, &eax, &ebx, &ecx, &edx) != 0 && (ecx & (1u << 5)) != 0;
  f.avx2 = __builtin_cpu_supports("avx2");
  f.avx512f = __builtin_cpu_supports("avx512f");
  f.avx512dq = __builtin_cpu_supports("avx512dq");
  f.avx512cd = __builtin_cpu_supports("avx512cd");
  f.avx512bw = __builtin_cpu_supports("avx512bw");
  f.avx512vl = __builtin_cpu_supports("avx512vl");
  f.avx512vbmi = __builtin_cpu_supports("avx512vbmi");
  f.avx512vbmi2 = __builtin_cpu_supports("avx512vbmi2");
#endif
  return f;
}

}  // namespace

const CpuFeatures& cpu_features() {
  static const CpuFeatures features = look_up();
  return features;
}

}  // namespace critter::detail
