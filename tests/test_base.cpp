// test_base.cpp: the ground floor (lib/base): CRC-32 against the standard check value and in pieces, the
// portable RNG against an independent implementation of PCG32 with skirt's seeding (numbers computed in
// Python from the algorithm's definition), and the monotonic clock.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "base/clock.hpp"
#include "base/crc32.hpp"
#include "base/rng.hpp"

namespace {

TEST(BaseCrc32, StandardCheckValueAndPieces) {
  const char* s = "123456789";
  EXPECT_EQ(skirt::crc32(s, 9), 0xCBF43926u);  // the CRC-32/ISO-HDLC check value
  EXPECT_EQ(skirt::crc32(s + 4, 5, skirt::crc32(s, 4)), 0xCBF43926u);
  EXPECT_EQ(skirt::crc32(nullptr, 0), 0u);
  std::vector<unsigned char> big(3 << 20, 0xA5);
  const uint32_t whole = skirt::crc32(big.data(), big.size());
  EXPECT_EQ(skirt::crc32(big.data() + 1000, big.size() - 1000, skirt::crc32(big.data(), 1000)), whole);
  big[12345] ^= 1;
  EXPECT_NE(skirt::crc32(big.data(), big.size()), whole);
}

TEST(BaseRng, MatchesAnIndependentPcg32) {
  skirt::Rng r(12345);
  EXPECT_EQ(r.next(), 0x93a0629cu);
  EXPECT_EQ(r.next(), 0x2649c314u);
  EXPECT_EQ(r.next(), 0x258ac6beu);
  EXPECT_EQ(r.next(), 0xdd21c77eu);
}

TEST(BaseRng, UniformAndBelowStayInRange) {
  skirt::Rng a(7), b(7), c(8);
  double sum = 0;
  int differ = 0;
  for (int i = 0; i < 20000; ++i) {
    const float u = a.uniform();
    ASSERT_GE(u, 0.f);
    ASSERT_LT(u, 1.f);
    EXPECT_EQ(u, b.uniform());
    differ += u != c.uniform();
    sum += u;
    ASSERT_LT(a.below(10), 10u);
    (void)b.below(10);
    (void)c.below(10);
  }
  EXPECT_NEAR(sum / 20000, 0.5, 0.01);
  EXPECT_GT(differ, 19900);
}

TEST(BaseRng, NormalHasUnitMomentsAndShuffleIsAPermutation) {
  skirt::Rng g(99);
  double s1 = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = g.normal();
    ASSERT_TRUE(std::isfinite(x));
    s1 += x, s2 += x * x;
  }
  EXPECT_NEAR(s1 / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.02);
  std::vector<int> v(1000), w;
  for (int i = 0; i < 1000; ++i) v[i] = i;
  w = v;
  skirt::Rng a(5), b(5);
  a.shuffle(v);
  b.shuffle(w);
  EXPECT_EQ(v, w);  // the same seed, the same order
  int moved = 0;
  for (int i = 0; i < 1000; ++i) moved += v[i] != i;
  EXPECT_GT(moved, 950);
  std::sort(v.begin(), v.end());
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(v[i], i);
}

TEST(BaseClock, IsMonotonic) {
  const double t0 = skirt::now_seconds();
  double t = t0;
  for (int i = 0; i < 1000; ++i) {
    const double u = skirt::now_seconds();
    ASSERT_GE(u, t);
    t = u;
  }
  EXPECT_GE(t, t0);
}

}  // namespace
