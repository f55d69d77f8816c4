#include "util/cpu.hpp"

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
  f.avx2 = __builtin_cpu_supports("avx2");
  f.avx512f = __builtin_cpu_supports("avx512f");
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
