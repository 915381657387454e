// test_gemm_cpu.cpp: the CPU GEMM kernel (kernels/gemm_cpu.cl, gemm()'s "cpu" path) against a plain
// C++ reference: both op(B) forms, m/n/k tails of the 32x12 and 48x8 tiles and of the k block,
// offsets, leading dimensions, alpha/beta (beta = 0 must not read C), strided batches, and the k-split
// driver of long inner dimensions, for each micro-tile family (16 x 6 / 16 x 3 for 8- and 4-float
// registers too). The path is forced on, so the tests also run on a GPU device.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "runtime/buffer.hpp"
#include "runtime/device.hpp"
#include "runtime/gemm.hpp"
#include "runtime/gemm_cpu_plan.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;

namespace {

struct Case {
  Trans tb;
  size_t m, n, k;
  float alpha, beta;
  size_t a_off = 0, b_off = 0, c_off = 0, ld_pad = 0;
  size_t batch = 1, stride_pad = 0;  // batch count; extra elements between batch items
  Trans ta = Trans::kNo;             // kYes: the k-outer driver's transposed A (weight gradients)
};

// C[b] = alpha * A[b] * op(B[b]) + beta * C[b] in double, column-major like gemm().
std::vector<float> reference(const Case& c, const std::vector<float>& a, const std::vector<float>& b,
                             const std::vector<float>& c0, size_t lda, size_t ldb, size_t ldc, const GemmBatch& gb) {
  std::vector<float> out = c0;
  for (size_t q = 0; q < c.batch; ++q)
    for (size_t j = 0; j < c.n; ++j)
      for (size_t i = 0; i < c.m; ++i) {
        double s = 0;
        for (size_t l = 0; l < c.k; ++l) {
          const double av = c.ta == Trans::kYes ? a[c.a_off + q * gb.a_stride + l + i * lda]
                                                : a[c.a_off + q * gb.a_stride + i + l * lda];
          const double bv = c.tb == Trans::kYes ? b[c.b_off + q * gb.b_stride + j + l * ldb]
                                                : b[c.b_off + q * gb.b_stride + l + j * ldb];
          s += av * bv;
        }
        const size_t ci = c.c_off + q * gb.c_stride + i + j * ldc;
        out[ci] = float(c.alpha * s + (c.beta == 0.f ? 0.0 : double(c.beta) * c0[ci]));
      }
  return out;
}

// Runs one case; returns the max |error| over C and checks that everything outside the C blocks
// (offsets, ld padding, batch gaps) is untouched. With nan_c, C starts as NaN (beta must be 0).
double run_case(const Case& c, uint32_t seed, bool nan_c = false) {
  Runtime& rt = test::runtime();
  EXPECT_STREQ(gemm_path(rt, c.ta, c.tb, c.m, c.n, c.k), "cpu");
  const size_t br = c.tb == Trans::kNo ? c.k : c.n, bc = c.tb == Trans::kNo ? c.n : c.k;
  const size_t ar = c.ta == Trans::kNo ? c.m : c.k, ac = c.ta == Trans::kNo ? c.k : c.m;
  const size_t lda = ar + c.ld_pad, ldb = br + c.ld_pad, ldc = c.m + c.ld_pad;
  GemmBatch gb{c.batch, lda * ac + c.stride_pad, ldb * bc + c.stride_pad, ldc * c.n + c.stride_pad};
  auto ha = test::random_floats(c.a_off + gb.a_stride * c.batch, seed);
  auto hb = test::random_floats(c.b_off + gb.b_stride * c.batch, seed + 1);
  auto hc = test::random_floats(c.c_off + gb.c_stride * c.batch, seed + 2);
  std::vector<bool> in_c(hc.size(), false);
  for (size_t q = 0; q < c.batch; ++q)
    for (size_t j = 0; j < c.n; ++j)
      for (size_t i = 0; i < c.m; ++i) in_c[c.c_off + q * gb.c_stride + i + j * ldc] = true;
  if (nan_c)
    for (size_t i = 0; i < hc.size(); ++i)
      if (in_c[i]) hc[i] = std::numeric_limits<float>::quiet_NaN();
  Buffer da = Buffer::from(rt, ha), db = Buffer::from(rt, hb), dc = Buffer::from(rt, hc);
  gemm(rt, c.ta, c.tb, c.m, c.n, c.k, c.alpha, da.mem(), c.a_off, lda, db.mem(), c.b_off, ldb, c.beta, dc.mem(),
       c.c_off, ldc, gb);
  const auto out = dc.to_vector(rt);
  const auto ref = reference(c, ha, hb, hc, lda, ldb, ldc, gb);
  double err = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    if (in_c[i]) {
      const double e = std::abs(double(out[i]) - double(ref[i]));
      err = std::max(err, std::isnan(e) ? std::numeric_limits<double>::infinity() : e);
    } else {
      EXPECT_EQ(out[i], hc[i]) << "element " << i << " outside C was written";
    }
  }
  return err;
}

// Float accumulation over k terms of magnitude <= 1: a few ulps per term (wrong results are O(1)).
double tol(size_t k, float alpha, float beta) {
  return 4e-6 * double(k) * std::max(1.f, std::abs(alpha)) + 1e-5 * std::max(1.f, std::abs(beta));
}

class GemmCpu : public ::testing::Test {
 protected:
  void SetUp() override {
    const DeviceInfo& d = test::runtime().info();
    if (d.platform_name.find("rusticl") != std::string::npos)
      GTEST_SKIP() << "the CPU GEMM kernel is PoCL's: on Rusticl (" << d.driver_version
                   << ") it gives wrong results (self-test max rel. error 0.24), so gemm() takes CLBlast there";
    gemm_set_cpu_kernel(GemmCpuKernel::kAlways);
  }
  void TearDown() override { gemm_set_cpu_kernel(GemmCpuKernel::kAuto); }
};

// The numeric cases once per micro-tile family, whatever the device's registers: 16 (32 x 12 and 48 x 8),
// 8 (16 x 6, AVX2), 4 (16 x 3, SSE).
class GemmCpuTiles : public GemmCpu, public ::testing::WithParamInterface<size_t> {
 protected:
  void SetUp() override {
    GemmCpu::SetUp();
    gemm_set_cpu_tile_width(GetParam());
  }
  void TearDown() override {
    gemm_set_cpu_tile_width(0);
    GemmCpu::TearDown();
  }
};

}  // namespace

TEST_P(GemmCpuTiles, TailsOfTilesAndKBlocksInBothForms) {
  // m: one tile, tile tails (32- and 48-row tiles), several work-items; n: 12/8-column tiles and tails
  // (n = 40, 64 pick the 48 x 8 tile); k: below, at and past the 128 k block.
  const size_t shapes[][3] = {{32, 17, 17},   {33, 24, 31},    {47, 40, 128}, {100, 41, 129}, {333, 64, 300},
                              {1000, 36, 77}, {1537, 257, 19}, {48, 17, 256}, {2049, 100, 40}};
  for (Trans tb : {Trans::kNo, Trans::kYes})
    for (const auto& s : shapes) {
      Case c{tb, s[0], s[1], s[2], 1.f, 0.f};
      EXPECT_LE(run_case(c, 7), tol(c.k, 1.f, 0.f)) << "tb=" << int(tb) << " m=" << c.m << " n=" << c.n << " k=" << c.k;
    }
}

TEST_P(GemmCpuTiles, SkinnyShapes) {
  // Few output columns (the 256 -> 3 and -> 22 heads, a small UNet's 4..16 channels) and short inner
  // dimensions (their backward, k = 1..16), with tails, offsets, padding, alpha/beta and batches.
  for (Trans tb : {Trans::kNo, Trans::kYes})
    for (size_t small : {size_t(1), size_t(3), size_t(8), size_t(16)}) {
      Case c{tb, 1000 + 37, small, 256, 0.5f, -1.f, 3, 5, 7, 2};
      EXPECT_LE(run_case(c, 61), tol(c.k, 1.f, 1.f)) << "n=" << small << " tb=" << int(tb);
      Case d{tb, 777, 72, small, 1.f, 0.f, 0, 0, 0, 1, 2, 3};
      EXPECT_LE(run_case(d, 62, /*nan_c=*/true), tol(d.k, 1.f, 0.f)) << "k=" << small << " tb=" << int(tb);
    }
}

TEST_P(GemmCpuTiles, AlphaBetaOffsetsAndLeadingDimensions) {
  for (Trans tb : {Trans::kNo, Trans::kYes})
    for (auto [alpha, beta] : {std::pair{0.5f, -1.5f}, std::pair{2.f, 0.f}, std::pair{1.f, 1.f}}) {
      Case c{tb, 333, 40, 77, alpha, beta, 5, 7, 9, 3};
      EXPECT_LE(run_case(c, 21), tol(c.k, alpha, beta)) << "tb=" << int(tb) << " alpha=" << alpha << " beta=" << beta;
      Case d{tb, 130, 29, 260, alpha, beta, 1, 2, 3, 1};
      EXPECT_LE(run_case(d, 22), tol(d.k, alpha, beta)) << "tb=" << int(tb) << " alpha=" << alpha << " beta=" << beta;
    }
}

TEST_P(GemmCpuTiles, BetaZeroDoesNotReadC) {
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Case c{tb, 97, 30, 150, 1.5f, 0.f, 0, 0, 4, 2};
    EXPECT_LE(run_case(c, 3, /*nan_c=*/true), tol(c.k, 1.5f, 0.f)) << "tb=" << int(tb);
    Case d{tb, 256, 256, 9000, 1.f, 0.f};  // the k-split driver
    EXPECT_LE(run_case(d, 4, /*nan_c=*/true), tol(d.k, 1.f, 0.f)) << "tb=" << int(tb);
  }
}

TEST_P(GemmCpuTiles, StridedBatches) {
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Case c{tb, 300, 64, 32, 1.f, 0.f};
    c.batch = 3;
    EXPECT_LE(run_case(c, 11), tol(c.k, 1.f, 0.f)) << "tb=" << int(tb);
    Case d{tb, 77, 19, 140, -1.f, 0.5f, 3, 1, 2, 1};
    d.batch = 4, d.stride_pad = 5;
    EXPECT_LE(run_case(d, 12), tol(d.k, 1.f, 0.5f)) << "tb=" << int(tb);
  }
}

TEST_P(GemmCpuTiles, LongInnerDimensionIsSplitAndSummed) {
  // Weight-gradient shapes: small C, long k, with a remainder slice, partial m tiles and beta.
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Case c{tb, 128, 144, 9360 + 37, 1.f, 1.f};
    EXPECT_LE(run_case(c, 31), tol(c.k, 1.f, 1.f)) << "tb=" << int(tb);
    Case d{tb, 100, 40, 20000, 0.5f, -2.f, 3, 5, 7, 2};
    EXPECT_LE(run_case(d, 32), tol(d.k, 1.f, 2.f)) << "tb=" << int(tb);
  }
}

TEST_P(GemmCpuTiles, TransposedAInTheKOuterDriver) {
  // dW = dY^T X on channel-first operands: A^T with rows contiguous along the long k.
  for (Trans tb : {Trans::kNo, Trans::kYes}) {
    Case c{tb, 128, 144, 9360 + 37, 1.f, 1.f};
    c.ta = Trans::kYes;
    EXPECT_LE(run_case(c, 41), tol(c.k, 1.f, 1.f)) << "tb=" << int(tb);
    Case d{tb, 100, 40, 20000, 0.5f, -2.f, 3, 5, 7, 2};
    d.ta = Trans::kYes;
    EXPECT_LE(run_case(d, 42), tol(d.k, 1.f, 2.f)) << "tb=" << int(tb);
    Case e{tb, 33, 256, 9000, 1.f, 0.f};
    e.ta = Trans::kYes;
    EXPECT_LE(run_case(e, 43, /*nan_c=*/true), tol(e.k, 1.f, 0.f)) << "tb=" << int(tb);
    Case f{tb, 64, 300, 700, 1.f, 1.f, 1, 2, 3, 1};  // short k: one slice
    f.ta = Trans::kYes;
    EXPECT_LE(run_case(f, 44), tol(f.k, 1.f, 1.f)) << "tb=" << int(tb);
  }
  // A tall C (m > n, conv weight gradients): run as (B^T A)^T, the slices reduced transposed.
  for (auto [m, n, k] : {std::array<size_t, 3>{1500, 48, 5000}, std::array<size_t, 3>{2304, 256, 300}}) {
    Case g{Trans::kNo, m, n, k, 0.5f, -1.f, 4, 2, 6, 3};
    g.ta = Trans::kYes;
    EXPECT_LE(run_case(g, 45), tol(g.k, 1.f, 1.f)) << "m=" << m << " n=" << n;
  }
}

TEST_F(GemmCpu, PathsAndOverrides) {
  Runtime& rt = test::runtime();
  // Skinny shapes too (the skinny kernels only without the CPU kernel); transposed A only in the
  // k-outer driver (small m, long k).
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 3, 256), "cpu");
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kNo, 50048, 256, 3), "cpu");
  EXPECT_STREQ(gemm_path(rt, Trans::kYes, Trans::kNo, 256, 256, 50048), "cpu");
  EXPECT_STREQ(gemm_path(rt, Trans::kYes, Trans::kNo, 256, 256, 1000), "cpu");
  EXPECT_STREQ(gemm_path(rt, Trans::kYes, Trans::kNo, 4096, 256, 50048), "cpu");  // as (B^T A)^T
  EXPECT_STREQ(gemm_path(rt, Trans::kYes, Trans::kNo, 2048, 2048, 50048), "clblast");
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 256, 256), "cpu");
  gemm_set_cpu_kernel(GemmCpuKernel::kNever);
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 256, 256), "clblast");
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 3, 256), "skinny");
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
  const bool cpu = (rt.info().type & CL_DEVICE_TYPE_CPU) &&
                   (rt.info().platform_name.find("Portable Computing Language") != std::string::npos ||
                    rt.info().platform_name.find("Intel(R) OpenCL") != std::string::npos);
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 256, 256), cpu ? "cpu" : "clblast");
  gemm_force_clblast(true);
  gemm_set_cpu_kernel(GemmCpuKernel::kAlways);
  EXPECT_STREQ(gemm_path(rt, Trans::kNo, Trans::kYes, 50048, 256, 256), "clblast");
  gemm_force_clblast(false);
}

TEST_F(GemmCpu, DefaultRouteOnCpuRuntimes) {
  // Without an override the CPU kernel runs on PoCL's and Intel's CPU runtimes, not on other CPU
  // platforms (Mesa's Rusticl runs work-items as SIMD lanes) nor on Intel's GPU platform.
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
  DeviceInfo d;
  d.type = CL_DEVICE_TYPE_CPU;
  d.compute_units = 2;
  d.local_mem_bytes = 256 * 1024;  // Intel's CPU runtime
  d.platform_name = "Intel(R) OpenCL";
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 256, 256), "cpu");
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 22, 256), "cpu");
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 3, 256), "cpu");
  d.platform_name = "rusticl";
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 256, 256), "clblast");
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 3, 256), "skinny");
  d.platform_name = "Intel(R) OpenCL Graphics";
  d.type = CL_DEVICE_TYPE_GPU;
  EXPECT_STREQ(gemm_path(d, Trans::kNo, Trans::kYes, 50048, 256, 256), "clblast");
}

TEST_F(GemmCpu, LocalMemoryBelowThePacksFallsBackToClblast) {
  // A CPU device with too little local memory for even one micro-tile's pack: CLBlast runs every form.
  DeviceInfo small;
  small.type = CL_DEVICE_TYPE_CPU;
  small.compute_units = 2;
  small.local_mem_bytes = 16 * 1024;
  EXPECT_STREQ(gemm_path(small, Trans::kNo, Trans::kYes, 50048, 256, 256), "clblast");  // 48 x 128 pack: 24 KiB
  EXPECT_STREQ(gemm_path(small, Trans::kYes, Trans::kNo, 256, 256, 50048), "clblast");
  // 48 KiB (a GPU's): the k-outer driver fits with fewer rows per work-item; the streaming one fits.
  DeviceInfo mid = small;
  mid.local_mem_bytes = 48 * 1024;
  EXPECT_STREQ(gemm_path(mid, Trans::kNo, Trans::kYes, 50048, 256, 256), "cpu");
  EXPECT_STREQ(gemm_path(mid, Trans::kYes, Trans::kNo, 256, 256, 50048), "cpu");
}

TEST_F(GemmCpu, TileWidthIsTheWiderOfPreferredAndNative) {
  // Intel's CPU runtime reports preferred 1 / native 8 on an AVX2 machine; PoCL 8 / 8 there, 16 / 16 with
  // AVX-512; a device that reports neither keeps the 16-float family.
  DeviceInfo d;
  d.type = CL_DEVICE_TYPE_CPU;
  const std::array<std::array<cl_uint, 3>, 6> cases{
      {{1, 8, 8}, {8, 8, 8}, {16, 16, 16}, {0, 0, 16}, {4, 4, 4}, {1, 1, 4}}};
  for (const auto& c : cases) {
    d.preferred_vector_width_float = c[0];
    d.native_vector_width_float = c[1];
    EXPECT_EQ(skirt::detail::cpu_tile_width(d), size_t(c[2])) << "preferred " << c[0] << " native " << c[1];
  }
}

TEST_P(GemmCpuTiles, AgreesWithClblast) {
  Runtime& rt = test::runtime();
  const size_t m = 640, n = 96, k = 200;
  auto ha = test::random_floats(m * k, 1), hb = test::random_floats(n * k, 2);
  Buffer da = Buffer::from(rt, ha), db = Buffer::from(rt, hb), c1(rt, m * n * 4), c2(rt, m * n * 4);
  gemm(rt, Trans::kNo, Trans::kYes, m, n, k, 1.f, da.mem(), 0, m, db.mem(), 0, n, 0.f, c1.mem(), 0, m);
  gemm_force_clblast(true);
  gemm(rt, Trans::kNo, Trans::kYes, m, n, k, 1.f, da.mem(), 0, m, db.mem(), 0, n, 0.f, c2.mem(), 0, m);
  gemm_force_clblast(false);
  const auto v1 = c1.to_vector(rt), v2 = c2.to_vector(rt);
  double err = 0;
  for (size_t i = 0; i < v1.size(); ++i) err = std::max(err, double(std::abs(v1[i] - v2[i])));
  EXPECT_LE(err, tol(k, 1.f, 0.f));
}

INSTANTIATE_TEST_SUITE_P(TileWidths, GemmCpuTiles, ::testing::Values(size_t(16), size_t(8), size_t(4)),
                         [](const ::testing::TestParamInfo<size_t>& i) { return "vw" + std::to_string(i.param); });
