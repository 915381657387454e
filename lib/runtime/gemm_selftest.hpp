// gemm_selftest.hpp: times one GEMM shape on the device in the point-MLP layout and checks sampled
// entries against a double-precision host reference (for `skirt info`, tuning and benchmarks).
#pragma once

#include <cstddef>
#include <string>

namespace skirt {

class Runtime;

struct GemmMeasurement {
  size_t m = 0, n = 0, k = 0;
  double median_seconds = 0, gflops = 0, max_rel_error = 0;
  std::string path;
};

// Y[n][m] = X[k][m]ᵀ-layout · W[k][n] (column-major C = A·Bᵀ); `repeats` timed calls after a warm-up.
GemmMeasurement measure_gemm(Runtime& rt, size_t m, size_t n, size_t k, int repeats);

}  // namespace skirt
