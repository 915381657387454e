// test_nn_im2col.cpp: the kernels that turn convolutions into GEMMs (kernels/nn_im2col.cl) and the
// weight-gradient path (nn::outer_accumulate), each against a plain C++ reference, on map views with
// channel offsets and batches whose merged pixel count is not a multiple of the GEMM padding.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "nn/conv.hpp"
#include "nn/ops.hpp"
#include "nn/tensor.hpp"
#include "nn/wgrad.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;
using namespace skirt::nn;
using skirt::test::random_floats;
using skirt::test::runtime;

namespace {

// Calls f(r, p, xi) for every tap of a conv geometry that lands inside the input: col row r, column p,
// input element xi of x [B][C][H][W] (the pairs im2col copies and col2im sums back).
template <class F>
void for_each_tap(const ConvShape& s, F f) {
  for (size_t c = 0; c < s.c_in; ++c)
    for (int ky = 0; ky < s.ks; ++ky)
      for (int kx = 0; kx < s.ks; ++kx)
        for (size_t b = 0; b < s.B; ++b)
          for (size_t oy = 0; oy < s.ho; ++oy)
            for (size_t ox = 0; ox < s.wo; ++ox) {
              const long iy = long(oy) * s.st - s.pd + ky, ix = long(ox) * s.st - s.pd + kx;
              if (iy < 0 || ix < 0 || iy >= long(s.hi) || ix >= long(s.wi)) continue;
              f((c * s.ks + ky) * s.ks + kx, (b * s.ho + oy) * s.wo + ox, ((b * s.c_in + c) * s.hi + iy) * s.wi + ix);
            }
}

// Host im2col, col [K][ld] (pad columns 0).
std::vector<float> ref_im2col(const std::vector<float>& x, const ConvShape& s) {
  const size_t ld = s.ld();
  std::vector<float> col(s.K() * ld, 0.f);
  for_each_tap(s, [&](size_t r, size_t p, size_t xi) { col[r * ld + p] = x[xi]; });
  return col;
}

const ConvShape kShapes[] = {
    {3, 5, 16, 16, 4, 8, 8, 4, 2, 1},  // a down conv: 4x4 s2, P = 192 (ld 256)
    {2, 3, 9, 7, 2, 9, 7, 3, 1, 1},    // a 3x3 conv on a non-square map
    {2, 6, 2, 2, 3, 1, 1, 4, 2, 1},    // the innermost level: 2x2 -> 1x1
    {2, 2, 6, 5, 3, 8, 7, 3, 1, 2},    // padding 2 (a 3x3 unpadded conv's data gradient)
    {1, 2, 3, 3, 2, 1, 1, 5, 1, 1},    // a kernel wider than the padded map's interior
};

}  // namespace

TEST(NnIm2col, Im2colAndCol2imMatchTheReferenceAndAreAdjoint) {
  Runtime& rt = runtime();
  for (const ConvShape& s : kShapes) {
    // The conv input is a channel range [1, 1 + c_in) of a bigger map.
    MapTensor xt(rt, s.B, s.c_in + 2, s.hi, s.wi);
    const MapView x = xt.view().channels(1, s.c_in);
    const std::vector<float> xv = random_floats(s.B * s.c_in * s.hi * s.wi, 5);
    upload(rt, x, xv);
    const size_t ld = s.ld(), K = s.K();
    Buffer col(rt, K * ld * sizeof(float));
    col.fill(rt, 7.f);  // junk: the kernel must write every column, pad included
    const std::string geo =
        "-DKS=" + std::to_string(s.ks) + " -DST=" + std::to_string(s.st) + " -DPD=" + std::to_string(s.pd);
    cl_kernel k = rt.kernel("nn_im2col", "skirt_nn_im2col", geo);
    set_args(k, x.mem, u32(x.off), u32(x.bs), u32(s.hi), u32(s.wi), u32(s.ho), u32(s.wo), u32(s.B), col.mem(), u32(ld));
    launch2d(rt, k, K, s.B, 1, 1);
    cl_kernel kp = rt.kernel("nn_im2col", "skirt_nn_im2col_pad");
    set_args(kp, col.mem(), u32(s.P()), u32(ld));
    launch2d(rt, kp, ld - s.P(), K, 64, 1);
    const std::vector<float> want = ref_im2col(xv, s), got = col.to_vector(rt);
    for (size_t i = 0; i < want.size(); ++i) ASSERT_EQ(got[i], want[i]) << "im2col at " << i;

    // col2im with bias and accumulation against the adjoint of the reference: <im2col(x), c> = <x, col2im(c)>.
    std::vector<float> cv = random_floats(K * ld, 6);
    for (size_t r = 0; r < K; ++r)
      for (size_t p = s.P(); p < ld; ++p) cv[r * ld + p] = 0.f;
    col.write(rt, cv.data(), cv.size() * sizeof(float));
    const std::vector<float> bias = random_floats(s.c_in, 8), base = random_floats(xv.size(), 9);
    Buffer bb = Buffer::from(rt, bias);
    MapTensor dt(rt, s.B, s.c_in + 1, s.hi, s.wi);
    const MapView d = dt.view().channels(1, s.c_in);
    upload(rt, d, base);
    cl_kernel k2 = rt.kernel("nn_im2col", "skirt_nn_col2im", geo);
    set_args(k2, col.mem(), u32(ld), u32(s.ho), u32(s.wo), d.mem, u32(d.off), u32(d.bs), u32(s.c_in), u32(s.hi),
             u32(s.wi), u32(s.B), cl_int{1}, bb.mem(), u32(0), cl_int{1});
    launch3d(rt, k2, {s.wi, s.hi, s.c_in}, {8, 1, 1});
    const std::vector<float> dx = download(rt, d);
    // Reference col2im: scatter of each col entry to the pixel it came from.
    std::vector<double> ref(xv.size(), 0.0);
    for (size_t i = 0; i < ref.size(); ++i) ref[i] = base[i] + bias[(i / (s.hi * s.wi)) % s.c_in];
    for_each_tap(s, [&](size_t r, size_t p, size_t xi) { ref[xi] += cv[r * ld + p]; });
    for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(dx[i], ref[i], 1e-4) << "col2im at " << i;
  }
}

TEST(NnIm2col, MapRowsRoundTripWithBiasAndAccumulation) {
  Runtime& rt = runtime();
  const size_t B = 3, C = 4, H = 5, W = 7, hw = H * W, ld = round_up(B * hw, kGemmPointPad);
  MapTensor mt(rt, B, C + 3, H, W);
  const MapView m = mt.view().channels(2, C);
  const std::vector<float> mv = random_floats(B * C * hw, 11);
  upload(rt, m, mv);
  Buffer rows(rt, C * ld * sizeof(float));
  rows.fill(rt, 3.f);
  cl_kernel k = rt.kernel("nn_im2col", "skirt_nn_map_to_rows");
  set_args(k, m.mem, u32(m.off), u32(m.bs), u32(hw), u32(B), rows.mem(), u32(ld));
  launch2d(rt, k, B + 1, C, 1, 1);
  const std::vector<float> r = rows.to_vector(rt);
  for (size_t c = 0; c < C; ++c)
    for (size_t p = 0; p < ld; ++p) {
      const float want = p < B * hw ? mv[((p / hw) * C + c) * hw + p % hw] : 0.f;
      ASSERT_EQ(r[c * ld + p], want) << "map_to_rows at " << c << "," << p;
    }
  // rows_to_map: out = out + rows + bias.
  const std::vector<float> bias = random_floats(C, 12), base = random_floats(mv.size(), 13);
  Buffer bb = Buffer::from(rt, bias);
  upload(rt, m, base);
  cl_kernel k2 = rt.kernel("nn_im2col", "skirt_nn_rows_to_map");
  set_args(k2, rows.mem(), u32(ld), m.mem, u32(m.off), u32(m.bs), u32(hw), u32(C), u32(B), cl_int{1}, bb.mem(), u32(0),
           cl_int{1});
  launch3d(rt, k2, {hw, C, B}, {8, 1, 1});
  const std::vector<float> got = download(rt, m);
  for (size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], base[i] + mv[i] + bias[(i / hw) % C], 1e-6) << i;
}

TEST(NnIm2col, FlipWeightsAndMapFillBias) {
  Runtime& rt = runtime();
  // dst[j][i][T-1-t] (+)= src[i][j][t] for a 3x3 and a 4x4 kernel, at offsets in both buffers.
  for (int ks : {3, 4}) {
    const size_t R = 5, S = 3, T = size_t(ks) * ks, n = R * S * T, so = 2, dof = 3;
    const std::vector<float> sv = random_floats(so + n, 31), dv = random_floats(dof + n, 32);
    Buffer src = Buffer::from(rt, sv);
    const std::string geo = "-DKS=" + std::to_string(ks) + " -DST=1 -DPD=0";
    for (int acc : {0, 1}) {
      Buffer dst = Buffer::from(rt, dv);
      cl_kernel k = rt.kernel("nn_im2col", "skirt_nn_flip_weights", geo);
      set_args(k, src.mem(), u32(so), u32(R), u32(S), dst.mem(), u32(dof), cl_int{acc});
      launch3d(rt, k, {T, S, R}, {1, 1, 1});
      const std::vector<float> got = dst.to_vector(rt);
      for (size_t i = 0; i < dof; ++i) ASSERT_EQ(got[i], dv[i]);
      for (size_t i = 0; i < R; ++i)
        for (size_t j = 0; j < S; ++j)
          for (size_t t = 0; t < T; ++t) {
            const size_t di = dof + (j * R + i) * T + (T - 1 - t);
            const float want = (acc ? dv[di] : 0.f) + sv[so + (i * S + j) * T + t];
            ASSERT_EQ(got[di], want) << ks << " " << i << "," << j << "," << t;
          }
    }
  }
  // map_fill_bias writes bias[c] over a channel range of a map and nothing else.
  const size_t B = 2, C = 3, H = 4, W = 5, hw = H * W;
  MapTensor mt(rt, B, C + 2, H, W);
  mt.buf.fill(rt, 9.f);
  const MapView m = mt.view().channels(1, C);
  const std::vector<float> bias = random_floats(C + 1, 33);
  Buffer bb = Buffer::from(rt, bias);
  cl_kernel k = rt.kernel("nn_im2col", "skirt_nn_map_fill_bias");
  set_args(k, m.mem, u32(m.off), u32(m.bs), u32(hw), u32(C), u32(B), bb.mem(), u32(1));
  launch3d(rt, k, {hw, C, B}, {4, 1, 1});
  const std::vector<float> got = mt.buf.to_vector(rt);
  for (size_t b = 0; b < B; ++b)
    for (size_t c = 0; c < C + 2; ++c)
      for (size_t i = 0; i < hw; ++i) {
        const float want = c >= 1 && c <= C ? bias[c] : 9.f;
        ASSERT_EQ(got[(b * (C + 2) + c) * hw + i], want) << b << "," << c << "," << i;
      }
}

TEST(NnIm2col, OuterAccumulateMatchesTheReference) {
  Runtime& rt = runtime();
  struct Case {
    size_t r1, r2, n;
  };
  // Narrow kernel (r2 <= 16), the GEMM path (rows padded to its tile where CLBlast takes it), a long point
  // axis, r2 too wide for the k-outer driver's m (the swapped orientation on CPUs), and few points with
  // a wide r2 (on CPUs a point-major copy of P2 and the streaming driver: n <= 512 padded points).
  for (Case cs : {Case{20, 3, 300}, Case{20, 16, 300}, Case{37, 40, 300}, Case{144, 256, 1000}, Case{48, 32, 9000},
                  Case{48, 1500, 5000}, Case{30, 1100, 300}, Case{70, 2050, 20}}) {
    PointTensor a(rt, cs.r1 + 1, cs.n), b(rt, cs.r2, cs.n);
    const PointView p1 = a.rows(1, cs.r1), p2 = b.view();
    const std::vector<float> av = random_floats(cs.r1 * cs.n, 21), bv = random_floats(cs.r2 * cs.n, 22);
    upload(rt, p1, av);
    upload(rt, p2, bv);
    const size_t off = 5;
    std::vector<float> g0 = random_floats(off + cs.r1 * cs.r2, 23);
    Buffer g = Buffer::from(rt, g0);
    outer_accumulate(rt, p1, p2, g.mem(), off);
    const std::vector<float> got = g.to_vector(rt);
    for (size_t i = 0; i < cs.r1; ++i)
      for (size_t j = 0; j < cs.r2; ++j) {
        double s = g0[off + i * cs.r2 + j];
        for (size_t m = 0; m < cs.n; ++m) s += double(av[i * cs.n + m]) * bv[j * cs.n + m];
        ASSERT_NEAR(got[off + i * cs.r2 + j], s, 1e-3 * (1.0 + std::sqrt(double(cs.n))))
            << cs.r1 << "x" << cs.r2 << " at " << i << "," << j;
      }
    EXPECT_EQ(got[0], g0[0]);  // nothing before the offset is touched
  }
}

// The implicit-im2col product (gemm_implicit_conv): on PoCL it must run (the CPU GEMM kernel's device)
// and match the conv computed from the host im2col: rows of output pixels longer and shorter than a
// micro-tile, rows of 16, 32, 48 and 64 pixels (the whole-tile float16 pack, whose chunks clear of the edges
// load without bounds tests: 64 and 48 have such chunks) and others, several k blocks (K = 180,
// 500), column tails (n = 13), frames in a channel range of a bigger buffer, C at an offset with a frame
// stride, beta = 1 accumulation and a bias.
TEST(NnIm2col, ImplicitConvGemmMatchesTheHostIm2col) {
  Runtime& rt = runtime();
  struct Case {
    size_t B, c_in, hi, wi, ks, pd, n;
    bool bias;
    float beta;
  };
  // Each micro-tile family (32 x 12 / 48 x 8, 16 x 6, 16 x 3), whatever the device's registers.
  for (size_t vw : {16, 8, 4})
    for (Case cs : {Case{3, 20, 7, 70, 3, 1, 13, true, 0.f}, Case{2, 20, 9, 70, 5, 0, 13, false, 1.f},
                    Case{2, 4, 19, 17, 3, 1, 8, true, 1.f}, Case{1, 20, 30, 16, 5, 2, 40, false, 0.f},
                    Case{2, 6, 10, 32, 3, 1, 12, true, 1.f}, Case{2, 5, 9, 64, 3, 1, 12, true, 0.f},
                  Case{1, 3, 12, 48, 5, 2, 7, false, 1.f}}) {
      gemm_set_cpu_tile_width(vw);
      SCOPED_TRACE("tile width " + std::to_string(vw));
      const ConvShape s{
          cs.B,       cs.c_in, cs.hi,     cs.wi, cs.n, cs.hi + 2 * cs.pd - cs.ks + 1, cs.wi + 2 * cs.pd - cs.ks + 1,
          int(cs.ks), 1,       int(cs.pd)};
      const size_t hw = s.hi * s.wi, m = s.ho * s.wo, K = s.K(), cpad = 3;  // x: channels [1, 1 + c_in) of c_in + 3
      const size_t x_bs = (cs.c_in + cpad) * hw, c_zs = m * cs.n + 7, c_off = 5;
      std::vector<float> xall = random_floats(cs.B * x_bs, 31), w = random_floats(K * cs.n, 32),
                         bias = random_floats(cs.n + 2, 33), c0 = random_floats(c_off + cs.B * c_zs, 34);
      std::vector<float> x(cs.B * cs.c_in * hw);  // the frames' channel range, packed, for the reference
      for (size_t b = 0; b < cs.B; ++b)
        std::copy_n(xall.begin() + b * x_bs + hw, cs.c_in * hw, x.begin() + b * cs.c_in * hw);
      Buffer xb = Buffer::from(rt, xall), wb = Buffer::from(rt, w), bb = Buffer::from(rt, bias),
             cb = Buffer::from(rt, c0);
      const ImplicitConv cv{xb.mem(), hw, x_bs, cs.B, cs.c_in, cs.hi, cs.wi, cs.ks, cs.pd};
      ASSERT_TRUE(gemm_implicit_conv(rt, cv, cs.n, wb.mem(), 0, cs.beta, cb.mem(), c_off, c_zs,
                                     cs.bias ? bb.mem() : nullptr, 2))
          << "the CPU kernel's device must take the implicit path";
      const std::vector<float> got = cb.to_vector(rt), col = ref_im2col(x, s);
      for (size_t b = 0; b < cs.B; ++b)
        for (size_t j = 0; j < cs.n; ++j)
          for (size_t i = 0; i < m; ++i) {
            double want = cs.bias ? bias[2 + j] : 0.0;
            for (size_t l = 0; l < K; ++l) want += double(col[l * s.ld() + b * m + i]) * w[l + j * K];
            const size_t at = c_off + b * c_zs + i + j * m;
            want += cs.beta * double(c0[at]);
            ASSERT_NEAR(got[at], want, 1e-4 * (1 + std::fabs(want)))
                << "case hi " << cs.hi << " b " << b << " j " << j << " i " << i;
          }
      // The frame-stride gaps of C are left alone.
      for (size_t b = 0; b < cs.B; ++b)
        for (size_t g = m * cs.n; g < c_zs; ++g) ASSERT_EQ(got[c_off + b * c_zs + g], c0[c_off + b * c_zs + g]);
      // Operands that do not fit their buffers are errors (as gemm() checks them), not out-of-bounds access.
      Buffer small(rt, (m * cs.n - 1) * sizeof(float));
      EXPECT_THROW(gemm_implicit_conv(rt, cv, cs.n, wb.mem(), 0, 0.f, small.mem(), 0, 0), Error);
      EXPECT_THROW(gemm_implicit_conv(rt, cv, cs.n, wb.mem(), 1, 0.f, cb.mem(), c_off, c_zs), Error);
    }
  gemm_set_cpu_tile_width(0);
}
