// test_gemm.cpp: the GEMM entry point against Eigen at every shape the method uses (4 x 47,911 points
// through 256->256, 133->256, 389->256, 90->256, 256->3, 256->22), point counts that are not tile
// multiples, transposes, alpha/beta, offsets, strided batches, both routes (skinny and CLBlast).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "runtime/buffer.hpp"
#include "runtime/gemm.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;
using Mat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor>;

namespace {

struct Case {
  Trans ta, tb;
  size_t m, n, k;
  float alpha, beta;
  size_t a_off = 0, b_off = 0, c_off = 0, ld_pad = 0;
};

// Runs one case on the device and on Eigen; returns max |error| / (k * max|a| * max|b|) style scale.
double run_case(const Case& c, uint32_t seed) {
  Runtime& rt = test::runtime();
  const size_t ar = c.ta == Trans::kNo ? c.m : c.k, ac = c.ta == Trans::kNo ? c.k : c.m;
  const size_t br = c.tb == Trans::kNo ? c.k : c.n, bc = c.tb == Trans::kNo ? c.n : c.k;
  const size_t lda = ar + c.ld_pad, ldb = br + c.ld_pad, ldc = c.m + c.ld_pad;
  auto ha = test::random_floats(c.a_off + lda * ac, seed);
  auto hb = test::random_floats(c.b_off + ldb * bc, seed + 1);
  auto hc = test::random_floats(c.c_off + ldc * c.n, seed + 2);
  Buffer da = Buffer::from(rt, ha), db = Buffer::from(rt, hb), dc = Buffer::from(rt, hc);
  gemm(rt, c.ta, c.tb, c.m, c.n, c.k, c.alpha, da.mem(), c.a_off, lda, db.mem(), c.b_off, ldb, c.beta, dc.mem(),
       c.c_off, ldc);
  const auto out = dc.to_vector(rt);

  Eigen::Map<const Mat, 0, Eigen::OuterStride<>> A(ha.data() + c.a_off, ar, ac, Eigen::OuterStride<>(lda));
  Eigen::Map<const Mat, 0, Eigen::OuterStride<>> B(hb.data() + c.b_off, br, bc, Eigen::OuterStride<>(ldb));
  Eigen::Map<const Mat, 0, Eigen::OuterStride<>> C0(hc.data() + c.c_off, c.m, c.n, Eigen::OuterStride<>(ldc));
  Mat opA = c.ta == Trans::kNo ? Mat(A) : Mat(A.transpose());
  Mat opB = c.tb == Trans::kNo ? Mat(B) : Mat(B.transpose());
  Mat ref = c.alpha * (opA * opB) + c.beta * Mat(C0);
  double err = 0;
  for (size_t j = 0; j < c.n; ++j)
    for (size_t i = 0; i < c.m; ++i) err = std::max(err, double(std::abs(out[c.c_off + i + j * ldc] - ref(i, j))));
  // Entries outside the C block (padding, offsets) must be untouched.
  for (size_t i = 0; i < c.c_off; ++i) EXPECT_EQ(out[i], hc[i]);
  if (c.ld_pad)
    for (size_t j = 0; j < c.n; ++j)
      for (size_t i = c.m; i < ldc; ++i) EXPECT_EQ(out[c.c_off + i + j * ldc], hc[c.c_off + i + j * ldc]);
  return err;
}

// Float accumulation over k terms of magnitude <= 1: allow a few ulps per term (wrong results are O(1)).
double tol(size_t k, float alpha) { return 4e-6 * double(k) * std::max(1.f, std::abs(alpha)) + 1e-5; }

}  // namespace

// The point-MLP layout (column-major C = A·Bᵀ) at the method's shapes over 4 x 47,911 points.
class GemmMethodShapes : public ::testing::TestWithParam<std::pair<size_t, size_t>> {};

TEST_P(GemmMethodShapes, MatchesEigenAt4x47911Points) {
  const auto [k, n] = GetParam();
  const size_t m = 4 * 47911;  // not a multiple of 128: exercises CLBlast's padding path
  Case c{Trans::kNo, Trans::kYes, m, n, k, 1.f, 0.f};
  EXPECT_LE(run_case(c, 11), tol(k, 1.f))
      << "K=" << k << " N=" << n << " path " << gemm_path(test::runtime(), c.ta, c.tb, m, n, k);
}

INSTANTIATE_TEST_SUITE_P(
    Shapes, GemmMethodShapes,
    ::testing::Values(std::make_pair<size_t, size_t>(256, 256), std::make_pair<size_t, size_t>(133, 256),
                      std::make_pair<size_t, size_t>(389, 256), std::make_pair<size_t, size_t>(90, 256),
                      std::make_pair<size_t, size_t>(256, 3), std::make_pair<size_t, size_t>(256, 22)));

TEST(Gemm, PaddedPointCountRunsTheFastLayout) {
  Case c{Trans::kNo, Trans::kYes, 4 * 47911 + 100, 256, 256, 1.f, 0.f};
  c.m = (c.m + kGemmPointPad - 1) / kGemmPointPad * kGemmPointPad;
  EXPECT_LE(run_case(c, 3), tol(256, 1.f));
}

TEST(Gemm, AllTransposesAlphaBetaOffsetsAndLeadingDimensions) {
  for (Trans ta : {Trans::kNo, Trans::kYes})
    for (Trans tb : {Trans::kNo, Trans::kYes})
      for (size_t n : {size_t(3), size_t(40)}) {
        Case c{ta, tb, 333, n, 77, 0.5f, -1.5f, 5, 7, 9, 3};
        EXPECT_LE(run_case(c, 21), tol(77, 1.5f)) << "ta=" << int(ta) << " tb=" << int(tb) << " n=" << n << " path "
                                                  << gemm_path(test::runtime(), ta, tb, 333, n, 77);
      }
}

TEST(Gemm, SkinnyInnerDimensionForBackwardOfHeads) {
  // dX = dY · W for the 256 -> 3 head: k = 3 goes to the small-k kernel (CPU devices take the CPU
  // kernel, tested in test_gemm_cpu; it is off here so the skinny kernels are tested everywhere).
  gemm_set_cpu_kernel(GemmCpuKernel::kNever);
  Case c{Trans::kNo, Trans::kNo, 1000, 256, 3, 1.f, 0.f};
  EXPECT_STREQ(gemm_path(test::runtime(), c.ta, c.tb, c.m, c.n, c.k), "skinny");
  EXPECT_LE(run_case(c, 5), tol(3, 1.f));
  Case d{Trans::kNo, Trans::kNo, 1000, 256, 3, 2.f, 1.f};
  EXPECT_LE(run_case(d, 6), tol(3, 2.f));
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
}

TEST(Gemm, LongInnerDimensionIsSplitAndSummed) {
  // Weight-gradient shapes: dW(out x in) = dY^T X summed over many points, with a remainder slice.
  for (Trans ta : {Trans::kNo, Trans::kYes}) {
    Case c{ta, Trans::kNo, 128, 144, 9360 + 37, 1.f, 1.f};
    EXPECT_LE(run_case(c, 31), tol(c.k, 1.f)) << "ta=" << int(ta);
  }
  Case d{Trans::kYes, Trans::kYes, 64, 40, 20000, 0.5f, 0.f};
  EXPECT_LE(run_case(d, 32), tol(d.k, 1.f));
}

TEST(Gemm, BetaZeroIgnoresGarbageInC) {
  Runtime& rt = test::runtime();
  const size_t m = 200, n = 3, k = 16;
  std::vector<float> a(m * k, 1.f), b(n * k, 1.f), c(m * n, std::nanf(""));
  Buffer da = Buffer::from(rt, a), db = Buffer::from(rt, b), dc = Buffer::from(rt, c);
  gemm(rt, Trans::kNo, Trans::kYes, m, n, k, 1.f, da.mem(), 0, m, db.mem(), 0, n, 0.f, dc.mem(), 0, m);
  for (float v : dc.to_vector(rt)) ASSERT_EQ(v, float(k));
}

TEST(Gemm, StridedBatchBothRoutes) {
  Runtime& rt = test::runtime();
  // kNever: the skinny kernels and CLBlast; kAuto: the CPU kernel for both shapes on CPU devices.
  for (GemmCpuKernel mode : {GemmCpuKernel::kNever, GemmCpuKernel::kAuto})
    for (size_t n : {size_t(3), size_t(64)}) {
      gemm_set_cpu_kernel(mode);
      const size_t m = 300, k = 32, batch = 3;
      auto ha = test::random_floats(m * k * batch, 1), hb = test::random_floats(n * k * batch, 2);
      Buffer da = Buffer::from(rt, ha), db = Buffer::from(rt, hb), dc(rt, m * n * batch * 4);
      GemmBatch gb{batch, m * k, n * k, m * n};
      gemm(rt, Trans::kNo, Trans::kYes, m, n, k, 1.f, da.mem(), 0, m, db.mem(), 0, n, 0.f, dc.mem(), 0, m, gb);
      const auto out = dc.to_vector(rt);
      for (size_t bi = 0; bi < batch; ++bi) {
        Eigen::Map<const Mat> A(ha.data() + bi * m * k, m, k), B(hb.data() + bi * n * k, n, k);
        Mat ref = A * B.transpose();
        Eigen::Map<const Mat> C(out.data() + bi * m * n, m, n);
        EXPECT_LE((C - ref).cwiseAbs().maxCoeff(), tol(k, 1.f)) << "batch " << bi << " n=" << n;
      }
    }
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
}

TEST(Gemm, ForcedClblastAgreesWithSkinnyKernel) {
  Case c{Trans::kNo, Trans::kYes, 4096, 3, 256, 1.f, 0.f};
  gemm_set_cpu_kernel(GemmCpuKernel::kNever);
  EXPECT_STREQ(gemm_path(test::runtime(), c.ta, c.tb, c.m, c.n, c.k), "skinny");
  const double e1 = run_case(c, 9);
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
  gemm_force_clblast(true);
  EXPECT_STREQ(gemm_path(test::runtime(), c.ta, c.tb, c.m, c.n, c.k), "clblast");
  const double e2 = run_case(c, 9);
  gemm_force_clblast(false);
  EXPECT_LE(e1, tol(256, 1.f));
  EXPECT_LE(e2, tol(256, 1.f));
}

TEST(Gemm, RejectsMatricesThatDoNotFitTheirBuffers) {
  Runtime& rt = test::runtime();
  Buffer a(rt, 100 * 4), b(rt, 100 * 4), c(rt, 100 * 4);
  try {
    gemm(rt, Trans::kNo, Trans::kYes, 50, 3, 10, 1.f, a.mem(), 0, 50, b.mem(), 0, 3, 0.f, c.mem(), 0, 50);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidSize);
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
  }
  EXPECT_THROW(gemm(rt, Trans::kNo, Trans::kYes, 10, 3, 10, 1.f, nullptr, 0, 10, b.mem(), 0, 3, 0.f, c.mem(), 0, 10),
               Error);
  EXPECT_THROW(gemm(rt, Trans::kNo, Trans::kYes, 10, 3, 10, 1.f, a.mem(), 0, 5, b.mem(), 0, 3, 0.f, c.mem(), 0, 10),
               Error);
}
