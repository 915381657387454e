// fd_check.hpp: the finite-difference gradient check shared by the network test suites: central
// differences of L(x) = sum r * f(x) at random coordinates, compared with an analytic gradient.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

namespace skirt::test {

using Vec = std::vector<double>;
using Fn = std::function<Vec(const Vec&)>;

inline Vec to_d(const std::vector<float>& v) { return Vec(v.begin(), v.end()); }

inline double max_abs(const Vec& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

// Checks grad (dL/dx at x0) at up to `count` coordinates drawn with `seed`; tolerance relative to
// max(1, the largest finite difference).
inline void check_fd(const Fn& f, const Vec& x0, const Vec& r, const std::vector<float>& grad, double h = 1e-4,
                     size_t count = 48, uint32_t seed = 7, double tol = 2e-3) {
  ASSERT_EQ(grad.size(), x0.size());
  std::mt19937 gen(seed);
  std::vector<size_t> idx(x0.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::shuffle(idx.begin(), idx.end(), gen);
  if (idx.size() > count) idx.resize(count);
  Vec fd(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    Vec xp = x0, xm = x0;
    xp[idx[k]] += h;
    xm[idx[k]] -= h;
    const Vec yp = f(xp), ym = f(xm);
    double s = 0;
    for (size_t i = 0; i < r.size(); ++i) s += r[i] * (yp[i] - ym[i]);
    fd[k] = s / (2 * h);
  }
  const double scale = std::max(1.0, max_abs(fd));
  for (size_t k = 0; k < idx.size(); ++k) EXPECT_NEAR(grad[idx[k]], fd[k], tol * scale) << "coordinate " << idx[k];
}

}  // namespace skirt::test
