// rng.hpp: a small deterministic random generator (PCG32) with float helpers whose results do not
// depend on the standard library's distribution implementations (same seed -> same numbers everywhere,
// whatever the compiler and its standard library).
#pragma once

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

namespace skirt {

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(0), inc_((seed << 1u) | 1u) {
    next();
    state_ += seed ^ 0x853c49e6748fea9bULL;
    next();
  }
  uint32_t next() {
    const uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + inc_;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  // Uniform in [0, 1) with 24 random bits.
  float uniform() { return static_cast<float>(next() >> 8) * (1.f / 16777216.f); }
  // Uniform integer in [0, n) (n > 0), by multiply-shift.
  uint32_t below(uint32_t n) { return static_cast<uint32_t>((static_cast<uint64_t>(next()) * n) >> 32); }
  // Standard normal (Box-Muller on two uniforms, the first moved into (0, 1] so its log is finite).
  float normal() {
    const double u1 = (static_cast<double>(next() >> 8) + 1.0) * (1.0 / 16777216.0);
    const double u2 = static_cast<double>(next() >> 8) * (1.0 / 16777216.0);
    return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2));
  }
  // Fisher-Yates shuffle (std::shuffle's sequence differs between standard libraries; this one does not).
  template <class T>
  void shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(static_cast<uint32_t>(i))]);
  }

 private:
  uint64_t state_, inc_;
};

}  // namespace skirt
