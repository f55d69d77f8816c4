// The instruction sets that the kernels choose among at run time (internal): the pair sums, the
// binning of pass 1, the line count and the plain rows of the CSV reader, and the motion fields
// of pass 2. Each kernel is compiled for its set with a target attribute, and runs only where
// the processor reports that set.
#pragma once

namespace critter::detail {

// What this processor runs, looked up once (all false on a processor that is not x86-64).
struct CpuFeatures {
  bool popcnt = false;
  bool bmi = false;
  bool bmi2 = false;
  bool lzcnt = false;
  bool avx2 = false;
  bool avx512f = false;
  bool avx512dq = false;
  bool avx512cd = false;
  bool avx512bw = false;
  bool avx512vl = false;
  bool avx512vbmi = false;
  bool avx512vbmi2 = false;
};

// Safe to call from a static initializer (it does the compiler's CPU detection first).
const CpuFeatures& cpu_features();

}  // namespace critter::detail
