// gemm_selftest.cpp: the timed, checked GEMM run behind `skirt info` and `skirt tune`.
#include "runtime/gemm_selftest.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "base/rng.hpp"
#include "runtime/buffer.hpp"
#include "runtime/gemm.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

GemmMeasurement measure_gemm(Runtime& rt, size_t m, size_t n, size_t k, int repeats) {
  require(m > 0 && n > 0 && k > 0 && repeats > 0, ErrorCode::kInvalidArgument, "measure_gemm: empty shape");
  Rng gen(7);
  std::vector<float> x(k * m), w(k * n);
  for (auto& v : x) v = 2.f * gen.uniform() - 1.f;
  for (auto& v : w) v = 2.f * gen.uniform() - 1.f;
  Buffer bx = Buffer::from(rt, x), bw = Buffer::from(rt, w), by(rt, n * m * sizeof(float));
  auto run = [&] {
    gemm(rt, Trans::kNo, Trans::kYes, m, n, k, 1.f, bx.mem(), 0, m, bw.mem(), 0, n, 0.f, by.mem(), 0, m);
  };
  run();  // warm-up: compiles the kernels
  rt.finish();
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    rt.finish();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  GemmMeasurement out;
  out.m = m, out.n = n, out.k = k;
  out.median_seconds = t[t.size() / 2];
  out.gflops = 2.0 * double(m) * double(n) * double(k) / out.median_seconds * 1e-9;
  out.path = gemm_path(rt, Trans::kNo, Trans::kYes, m, n, k);
  // Check ~2000 sampled entries: Y[j][i] = sum_l X[l][i] * W[l][j].
  const auto y = by.to_vector(rt);
  for (int s = 0; s < 2000; ++s) {
    const size_t i = gen.below(static_cast<uint32_t>(m)), j = gen.below(static_cast<uint32_t>(n));
    double ref = 0, mag = 0;
    for (size_t l = 0; l < k; ++l) {
      ref += double(x[l * m + i]) * w[l * n + j];
      mag += std::abs(double(x[l * m + i]) * w[l * n + j]);
    }
    out.max_rel_error = std::max(out.max_rel_error, std::abs(y[j * m + i] - ref) / std::max(mag, 1e-30));
  }
  return out;
}

}  // namespace skirt
