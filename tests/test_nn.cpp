// test_nn.cpp: every nn op and layer on the OpenCL device against a plain double-precision C++
// reference (forward), and every backward against central finite differences of that reference.
// Gradient checks: loss L = sum(r * f(x)) with random r; dL/dx from the device backward must match
// (L(x + h e_i) - L(x - h e_i)) / 2h in double, within |err| <= 2e-3 * max(1, max |fd|) (fp32 device
// arithmetic vs an exact double derivative). Forward tolerances are stated per test.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "fd_check.hpp"
#include "nn/adam.hpp"
#include "nn/batchnorm.hpp"
#include "nn/conv.hpp"
#include "nn/grid_sample.hpp"
#include "nn/linear.hpp"
#include "nn/ops.hpp"
#include "nn/params.hpp"
#include "nn/tensor.hpp"
#include "nn/wgrad.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;
using namespace skirt::nn;
using skirt::test::random_floats;
using skirt::test::runtime;

namespace {

using test::check_fd;
using test::Fn;
using test::max_abs;
using test::to_d;
using test::Vec;

void expect_close(const std::vector<float>& got, const Vec& want, double tol, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  const double scale = std::max(1.0, max_abs(want));
  for (size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], want[i], tol * scale) << what << " at " << i;
}

// A point tensor filled from host rows [c][n]; padding columns get `pad_junk` to show they are ignored.
PointTensor make_points(Runtime& rt, size_t c, size_t n, const std::vector<float>& v, float pad_junk = 0.f) {
  PointTensor t(rt, c, n);
  if (pad_junk != 0.f) t.buf.fill(rt, pad_junk);
  t.upload(rt, v);
  return t;
}

double ref_act(const Activation& a, double x) {
  if (a.kind == ActKind::kSoftplus) return a.p0 * x > a.p1 ? x : std::log1p(std::exp(a.p0 * x)) / a.p0;
  if (a.kind == ActKind::kLeaky) return x > 0 ? x : a.p0 * x;
  return x;
}

}  // namespace

TEST(NnOps, ActivationsForwardBackward) {
  Runtime& rt = runtime();
  const size_t c = 5, n = 300;
  for (Activation a : {Activation::softplus(100.f, 20.f), Activation::softplus(1.f, 20.f), Activation::leaky_relu(0.2f),
                       Activation::relu()}) {
    std::vector<float> xv = random_floats(c * n, 3, -0.3f, 0.3f);
    for (auto& x : xv)
      if (std::fabs(x) < 1e-3f) x = 0.01f;  // keep FD away from the kink of (leaky) ReLU
    PointTensor x = make_points(rt, c, n, xv), y(rt, c, n), dy(rt, c, n), dx(rt, c, n);
    act_forward(rt, a, x.view(), y.view());
    Fn f = [&](const Vec& in) {
      Vec o(in.size());
      for (size_t i = 0; i < in.size(); ++i) o[i] = ref_act(a, in[i]);
      return o;
    };
    expect_close(y.download(rt), f(to_d(xv)), 1e-5, "act forward");
    std::vector<float> rv = random_floats(c * n, 4);
    dy.upload(rt, rv);
    act_backward(rt, a, x.view(), dy.view(), dx.view());
    check_fd(f, to_d(xv), to_d(rv), dx.download(rt), 1e-6);
    // Accumulate mode adds.
    act_backward(rt, a, x.view(), dy.view(), dx.view(), true);
    std::vector<float> g1 = dx.download(rt);
    act_backward(rt, a, x.view(), dy.view(), dy.view());  // in place
    std::vector<float> g0 = dy.download(rt);
    for (size_t i = 0; i < g0.size(); ++i) ASSERT_NEAR(g1[i], 2 * g0[i], 1e-6);
  }
}

TEST(NnOps, BiasAddRowSumCopyRows) {
  Runtime& rt = runtime();
  const size_t c = 7, n = 200;
  std::vector<float> yv = random_floats(c * n, 5);
  PointTensor y = make_points(rt, c, n, yv);
  ParameterStore store;
  size_t off = store.add("b", c);
  for (size_t i = 0; i < c; ++i) store.host(off)[i] = float(i) - 3.f;
  store.allocate(rt);
  bias_add(rt, y.view(), store.params(), off);
  std::vector<float> got = y.download(rt);
  for (size_t r = 0; r < c; ++r)
    for (size_t j = 0; j < n; ++j) ASSERT_NEAR(got[r * n + j], yv[r * n + j] + float(r) - 3.f, 1e-6);
  // Padding columns stay zero.
  std::vector<float> raw = y.buf.to_vector(rt);
  for (size_t r = 0; r < c; ++r)
    for (size_t j = n; j < y.ld; ++j) ASSERT_EQ(raw[r * y.ld + j], 0.f);
  bias_grad(rt, y.view(), store.grads(), off);
  std::vector<float> g = store.get_grads(rt);
  for (size_t r = 0; r < c; ++r) {
    double s = 0;
    for (size_t j = 0; j < n; ++j) s += got[r * n + j];
    ASSERT_NEAR(g[off + r], s, 1e-3);
  }
  // Concatenation into row blocks and accumulation.
  PointTensor cat(rt, 2 * c, n);
  copy_rows(rt, y.view(), cat.rows(c, c));
  copy_rows(rt, y.view(), cat.rows(c, c), true);
  std::vector<float> cv = cat.download(rt);
  for (size_t i = 0; i < c * n; ++i) {
    ASSERT_EQ(cv[i], 0.f);
    ASSERT_NEAR(cv[c * n + i], 2 * got[i], 1e-6);
  }
}

// scale_cols: every row of a block scaled by a one-row per-point factor (the LBS pin's freedom), against
// host products; rows outside the block and padding columns untouched.
TEST(NnOps, ScaleColsMultipliesEveryRowByThePointsFactor) {
  Runtime& rt = runtime();
  const size_t c = 6, n = 333;
  const std::vector<float> xv = random_floats(c * n, 31), sv = random_floats(n, 32, 0.f, 1.f);
  PointTensor x = make_points(rt, c, n, xv, 5.f), s = make_points(rt, 1, n, sv, -2.f);
  scale_cols(rt, x.rows(1, 4), s.view());
  const std::vector<float> got = x.download(rt);
  for (size_t r = 0; r < c; ++r)
    for (size_t j = 0; j < n; ++j) {
      const float want = r >= 1 && r < 5 ? xv[r * n + j] * sv[j] : xv[r * n + j];
      ASSERT_EQ(got[r * n + j], want) << r << " " << j;
    }
  const std::vector<float> all = x.buf.to_vector(rt);  // padding keeps make_points' fill
  for (size_t r = 0; r < c; ++r)
    for (size_t j = n; j < x.ld; ++j) ASSERT_EQ(all[r * x.ld + j], 5.f) << r << " " << j;
  PointTensor wrong(rt, 1, n + 1);
  EXPECT_THROW(scale_cols(rt, x.view(), wrong.view()), Error);
}

// The two-pass reductions (bias gradient, narrow weight gradient) over several chunks with a ragged
// last one, against double sums; padding columns hold junk that must not enter the sums.
TEST(NnOps, TwoPassReductionsOverManyChunks) {
  Runtime& rt = runtime();
  const size_t c = 5, n = 9001;
  ASSERT_GT(reduction_chunks(n).count, 2u);
  std::vector<float> xv = random_floats(c * n, 21), gv = random_floats(16 * n, 22);
  PointTensor x = make_points(rt, c, n, xv, 7.f), g = make_points(rt, 16, n, gv, -3.f);
  ParameterStore store;
  const size_t boff = store.add("b", c), w3 = store.add("w3", c * 3), w16 = store.add("w16", c * 16);
  store.allocate(rt);
  bias_grad(rt, x.view(), store.grads(), boff);
  outer_accumulate(rt, x.view(), g.rows(0, 3), store.grads(), w3);
  outer_accumulate(rt, x.view(), g.view(), store.grads(), w16);
  outer_accumulate(rt, x.view(), g.view(), store.grads(), w16);  // accumulates
  const std::vector<float> got = store.get_grads(rt);
  for (size_t r = 0; r < c; ++r) {
    double s = 0;
    for (size_t j = 0; j < n; ++j) s += xv[r * n + j];
    ASSERT_NEAR(got[boff + r], s, 1e-3 * (1 + std::fabs(s)));
    for (size_t o = 0; o < 16; ++o) {
      double d = 0;
      for (size_t j = 0; j < n; ++j) d += double(xv[r * n + j]) * gv[o * n + j];
      if (o < 3) ASSERT_NEAR(got[w3 + r * 3 + o], d, 1e-3 * (1 + std::fabs(d))) << r << " " << o;
      ASSERT_NEAR(got[w16 + r * 16 + o], 2 * d, 2e-3 * (1 + std::fabs(d))) << r << " " << o;
    }
  }
}

TEST(NnOps, PositionalEncoding) {
  Runtime& rt = runtime();
  const size_t d = 3, n = 150, L = 6;
  for (bool with_pi : {false, true}) {
    std::vector<float> xv = random_floats(d * n, 8, -1.f, 1.f);
    PointTensor x = make_points(rt, d, n, xv), y(rt, pe_channels(d, L), n), dx(rt, d, n), dy(rt, pe_channels(d, L), n);
    pe_forward(rt, x.view(), y.view(), L, with_pi);
    Fn f = [&](const Vec& in) {
      Vec o(pe_channels(d, L) * n);
      for (size_t i = 0; i < d; ++i)
        for (size_t j = 0; j < n; ++j) {
          double v = in[i * n + j];
          o[i * n + j] = v;
          for (size_t k = 0; k < L; ++k) {
            double fr = std::pow(2.0, double(k)) * (with_pi ? M_PI : 1.0);
            o[((1 + 2 * k) * d + i) * n + j] = std::sin(fr * v);
            o[((2 + 2 * k) * d + i) * n + j] = std::cos(fr * v);
          }
        }
      return o;
    };
    expect_close(y.download(rt), f(to_d(xv)), 5e-5, "pe forward");
    std::vector<float> rv = random_floats(pe_channels(d, L) * n, 9);
    dy.upload(rt, rv);
    pe_backward(rt, x.view(), dy.view(), dx.view(), L, with_pi);
    check_fd(f, to_d(xv), to_d(rv), dx.download(rt), 1e-6);
  }
}

TEST(NnOps, SoftmaxOverChannels) {
  Runtime& rt = runtime();
  const size_t c = 22, n = 130;
  std::vector<float> xv = random_floats(c * n, 10, -3.f, 3.f);
  PointTensor x = make_points(rt, c, n, xv), y(rt, c, n), dy(rt, c, n), dx(rt, c, n);
  softmax_forward(rt, x.view(), y.view());
  Fn f = [&](const Vec& in) {
    Vec o(in.size());
    for (size_t j = 0; j < n; ++j) {
      double mx = -1e300, s = 0;
      for (size_t r = 0; r < c; ++r) mx = std::max(mx, in[r * n + j]);
      for (size_t r = 0; r < c; ++r) s += std::exp(in[r * n + j] - mx);
      for (size_t r = 0; r < c; ++r) o[r * n + j] = std::exp(in[r * n + j] - mx) / s;
    }
    return o;
  };
  expect_close(y.download(rt), f(to_d(xv)), 1e-6, "softmax forward");
  std::vector<float> rv = random_floats(c * n, 11);
  dy.upload(rt, rv);
  softmax_backward(rt, y.view(), dy.view(), dx.view());
  check_fd(f, to_d(xv), to_d(rv), dx.download(rt), 1e-5);
}

// Linear y = W^T x + b with W[in_rows][out]; pad rows of the input get zero weights.
TEST(NnLayers, LinearForwardBackward) {
  Runtime& rt = runtime();
  struct Case {
    size_t in, in_pad, out;
  };
  // Narrow (out <= 16) kernel and the transposed fast-form GEMM, with and without padding to its tile.
  for (Case cs : {Case{20, 32, 16}, Case{20, 32, 3}, Case{20, 32, 40}, Case{20, 32, 128}, Case{128, 128, 128},
                  Case{130, 144, 256}}) {
    const size_t in = cs.in, in_pad = cs.in_pad, out = cs.out, n = 300;
    EXPECT_STREQ(outer_accumulate_path(out), out <= 16 ? "narrow" : "gemm");
    ParameterStore store(1);
    Linear lin(store, "fc", in_pad, out, LinearInit::pytorch_default(), {{in, in_pad}});
    store.allocate(rt);
    std::vector<float> p = store.get(rt);
    const size_t wo = lin.weight_offset(), bo = lin.bias_offset();
    const float bound = 1.f / std::sqrt(float(in));
    for (size_t k = 0; k < in_pad; ++k)
      for (size_t o = 0; o < out; ++o) {
        float w = p[wo + k * out + o];
        if (k >= in)
          ASSERT_EQ(w, 0.f);
        else
          ASSERT_LE(std::fabs(w), bound);
      }
    std::vector<float> xv = random_floats(in_pad * n, 12);
    for (size_t k = in; k < in_pad; ++k)
      for (size_t j = 0; j < n; ++j) xv[k * n + j] = 0.f;
    PointTensor x = make_points(rt, in_pad, n, xv), y(rt, out, n), dy(rt, out, n), dx(rt, in_pad, n);
    lin.forward(rt, x.view(), y.view());
    auto fwd = [&](const Vec& xx, const Vec& pp) {
      Vec o(out * n);
      for (size_t q = 0; q < out; ++q)
        for (size_t j = 0; j < n; ++j) {
          double s = pp[bo + q];
          for (size_t k = 0; k < in_pad; ++k) s += pp[wo + k * out + q] * xx[k * n + j];
          o[q * n + j] = s;
        }
      return o;
    };
    const Vec pd = to_d(p), xd = to_d(xv);
    expect_close(y.download(rt), fwd(xd, pd), 1e-5, "linear forward");
    std::vector<float> rv = random_floats(out * n, 13);
    dy.upload(rt, rv);
    const PointView dxv = dx.view();
    lin.backward(rt, x.view(), dy.view(), &dxv);
    check_fd([&](const Vec& xx) { return fwd(xx, pd); }, xd, to_d(rv), dx.download(rt), 1e-3);
    check_fd([&](const Vec& pp) { return fwd(xd, pp); }, pd, to_d(rv), store.get_grads(rt), 1e-3);
  }
}

namespace {
// Reference batch norm over channel c of a [B][C][L] layout (BatchNorm1d: B = 1, L = n), with an
// optional folded bias, affine params and a fused activation. Returns the output.
Vec ref_bn(const Vec& x, size_t B, size_t C, size_t L, const Vec& bias, const Vec& gamma, const Vec& beta,
           const Activation& act, bool training, const Vec& rm, const Vec& rv, double eps) {
  Vec y(x.size());
  for (size_t c = 0; c < C; ++c) {
    double mean = 0, var = 0;
    if (training) {
      for (size_t b = 0; b < B; ++b)
        for (size_t i = 0; i < L; ++i) mean += x[(b * C + c) * L + i] + bias[c];
      mean /= double(B * L);
      for (size_t b = 0; b < B; ++b)
        for (size_t i = 0; i < L; ++i) var += std::pow(x[(b * C + c) * L + i] + bias[c] - mean, 2);
      var /= double(B * L);
    } else {
      mean = rm[c];
      var = rv[c];
    }
    for (size_t b = 0; b < B; ++b)
      for (size_t i = 0; i < L; ++i) {
        double z = (x[(b * C + c) * L + i] + bias[c] - mean) / std::sqrt(var + eps);
        y[(b * C + c) * L + i] = ref_act(act, gamma[c] * z + beta[c]);
      }
  }
  return y;
}
}  // namespace

TEST(NnLayers, BatchNorm1dTrainEvalAndGradients) {
  Runtime& rt = runtime();
  const size_t C = 16, n = 250;
  for (Activation act : {Activation::none(), Activation::softplus(100.f, 20.f)}) {
    ParameterStore store(2);
    size_t boff = store.add("prev.bias", C);
    store.init_uniform(boff, C, 0.5f);
    BatchNorm bn(store, "bn", C, true);
    store.allocate(rt);
    // Non-trivial gamma/beta.
    std::vector<float> p = store.get(rt);
    const size_t goff = store.entry("bn.weight").offset, beoff = store.entry("bn.bias").offset;
    for (size_t c = 0; c < C; ++c) p[goff + c] = 0.5f + 0.1f * float(c), p[beoff + c] = 0.05f * float(c) - 0.3f;
    store.set(rt, p);
    std::vector<float> xv = random_floats(C * n, 14, -0.5f, 2.f);
    // Junk in padding columns must not reach the statistics.
    PointTensor x = make_points(rt, C, n, xv, 1000.f), y(rt, C, n), dy(rt, C, n), dx(rt, C, n);
    bn.forward(rt, x.view(), y.view(), true, act, long(boff));
    Vec bias(C), gam(C), bet(C), rm0(C, 0.0), rv0(C, 1.0);
    for (size_t c = 0; c < C; ++c) bias[c] = p[boff + c], gam[c] = p[goff + c], bet[c] = p[beoff + c];
    const Vec xd = to_d(xv);
    expect_close(y.download(rt), ref_bn(xd, 1, C, n, bias, gam, bet, act, true, rm0, rv0, 1e-5), 2e-4,
                 "bn1d train forward");
    // Running statistics: momentum 0.1, unbiased variance.
    std::vector<float> st = store.get_state(rt);
    for (size_t c = 0; c < C; ++c) {
      double mean = 0, var = 0;
      for (size_t j = 0; j < n; ++j) mean += xd[c * n + j] + bias[c];
      mean /= n;
      for (size_t j = 0; j < n; ++j) var += std::pow(xd[c * n + j] + bias[c] - mean, 2);
      EXPECT_NEAR(st[bn.running_mean_offset() + c], 0.1 * mean, 1e-5);
      EXPECT_NEAR(st[bn.running_var_offset() + c], 0.9 + 0.1 * var / (n - 1), 1e-5);
    }
    // Eval mode uses the running statistics.
    Vec rm(C), rv(C);
    for (size_t c = 0; c < C; ++c) rm[c] = st[bn.running_mean_offset() + c], rv[c] = st[bn.running_var_offset() + c];
    bn.forward(rt, x.view(), y.view(), false, act, long(boff));
    expect_close(y.download(rt), ref_bn(xd, 1, C, n, bias, gam, bet, act, false, rm, rv, 1e-5), 2e-4,
                 "bn1d eval forward");
    std::vector<float> st2 = store.get_state(rt);
    EXPECT_EQ(st, st2) << "eval mode must not update running statistics";
    // Gradients in training mode (batch statistics) and eval mode.
    for (bool training : {true, false}) {
      store.zero_grad(rt);
      bn.forward(rt, x.view(), y.view(), training, act, long(boff));
      std::vector<float> rvv = random_floats(C * n, 15);
      dy.upload(rt, rvv);
      bn.backward(rt, x.view(), dy.view(), dx.view(), training, act, long(boff));
      Vec rm_now(C), rv_now(C);
      std::vector<float> stn = store.get_state(rt);
      for (size_t c = 0; c < C; ++c)
        rm_now[c] = stn[bn.running_mean_offset() + c], rv_now[c] = stn[bn.running_var_offset() + c];
      auto f = [&](const Vec& xx) { return ref_bn(xx, 1, C, n, bias, gam, bet, act, training, rm_now, rv_now, 1e-5); };
      check_fd(f, xd, to_d(rvv), dx.download(rt), 1e-4);
      // Padding columns of dx stay zero.
      std::vector<float> raw = dx.buf.to_vector(rt);
      for (size_t c = 0; c < C; ++c)
        for (size_t j = n; j < dx.ld; ++j) ASSERT_EQ(raw[c * dx.ld + j], 0.f);
      // gamma and beta gradients.
      std::vector<float> g = store.get_grads(rt);
      Vec pg(2 * C);
      std::vector<float> pgf(2 * C);
      for (size_t c = 0; c < C; ++c)
        pg[c] = gam[c], pg[C + c] = bet[c], pgf[c] = g[goff + c], pgf[C + c] = g[beoff + c];
      auto fp = [&](const Vec& pp) {
        Vec gg(pp.begin(), pp.begin() + C), bb(pp.begin() + C, pp.end());
        return ref_bn(xd, 1, C, n, bias, gg, bb, act, training, rm_now, rv_now, 1e-5);
      };
      check_fd(fp, pg, to_d(rvv), pgf, 1e-4);
      // The folded-in bias is the BN's parameter: exactly zero gradient in training, FD in eval.
      std::vector<float> bg(g.begin() + boff, g.begin() + boff + C);
      if (training) {
        for (size_t c = 0; c < C; ++c) ASSERT_EQ(bg[c], 0.f) << c;
      } else {
        auto fb = [&](const Vec& bb) { return ref_bn(xd, 1, C, n, bb, gam, bet, act, false, rm_now, rv_now, 1e-5); };
        check_fd(fb, bias, to_d(rvv), bg, 1e-4);
      }
    }
  }
}

TEST(NnLayers, BatchNorm2dOnMapViewsWithLeakyRelu) {
  Runtime& rt = runtime();
  const size_t B = 3, C = 5, H = 4, W = 6, Ctot = 8;
  ParameterStore store;
  BatchNorm bn(store, "bn2d", C, false);
  store.allocate(rt);
  // Input and output are channel ranges of bigger (concatenation) buffers.
  MapTensor xt(rt, B, Ctot, H, W), yt(rt, B, Ctot, H, W), dyt(rt, B, C, H, W), dxt(rt, B, C, H, W);
  const MapView x = xt.view().channels(2, C), y = yt.view().channels(3, C);
  std::vector<float> xv = random_floats(B * C * H * W, 16, -1.f, 3.f);
  upload(rt, x, xv);
  const Activation act = Activation::leaky_relu(0.2f);
  bn.forward(rt, x, y, true, act);
  Vec one(C, 1.0), zero(C, 0.0);
  auto f = [&](const Vec& xx) { return ref_bn(xx, B, C, H * W, zero, one, zero, act, true, zero, one, 1e-5); };
  expect_close(download(rt, y), f(to_d(xv)), 2e-4, "bn2d forward");
  std::vector<float> rv = random_floats(B * C * H * W, 17);
  upload(rt, dyt.view(), rv);
  bn.backward(rt, x, dyt.view(), dxt.view(), true, act);
  check_fd(f, to_d(xv), to_d(rv), download(rt, dxt.view()), 1e-4);
}

namespace {
// Reference Conv2d: x [B][ci][hi][wi], w [co][ci][k][k] -> y [B][co][ho][wo].
Vec ref_conv(const Vec& x, const Vec& w, const Vec& bias, size_t B, size_t ci, size_t hi, size_t wi, size_t co, int k,
             int s, int p) {
  size_t ho = (hi + 2 * p - k) / s + 1, wo = (wi + 2 * p - k) / s + 1;
  Vec y(B * co * ho * wo);
  for (size_t b = 0; b < B; ++b)
    for (size_t o = 0; o < co; ++o)
      for (size_t oy = 0; oy < ho; ++oy)
        for (size_t ox = 0; ox < wo; ++ox) {
          double acc = bias.empty() ? 0.0 : bias[o];
          for (size_t c = 0; c < ci; ++c)
            for (int ky = 0; ky < k; ++ky)
              for (int kx = 0; kx < k; ++kx) {
                long iy = long(oy) * s - p + ky, ix = long(ox) * s - p + kx;
                if (iy < 0 || ix < 0 || iy >= long(hi) || ix >= long(wi)) continue;
                acc += w[((o * ci + c) * k + ky) * k + kx] * x[((b * ci + c) * hi + iy) * wi + ix];
              }
          y[((b * co + o) * ho + oy) * wo + ox] = acc;
        }
  return y;
}

// Reference ConvTranspose2d: x [B][ci][hi][wi], w [ci][co][k][k] -> y [B][co][ho][wo] (scatter form).
Vec ref_convt(const Vec& x, const Vec& w, size_t B, size_t ci, size_t hi, size_t wi, size_t co, int k, int s, int p) {
  size_t ho = (hi - 1) * s - 2 * p + k, wo = (wi - 1) * s - 2 * p + k;
  Vec y(B * co * ho * wo, 0.0);
  for (size_t b = 0; b < B; ++b)
    for (size_t c = 0; c < ci; ++c)
      for (size_t iy = 0; iy < hi; ++iy)
        for (size_t ix = 0; ix < wi; ++ix)
          for (size_t o = 0; o < co; ++o)
            for (int ky = 0; ky < k; ++ky)
              for (int kx = 0; kx < k; ++kx) {
                long oy = long(iy) * s - p + ky, ox = long(ix) * s - p + kx;
                if (oy < 0 || ox < 0 || oy >= long(ho) || ox >= long(wo)) continue;
                y[((b * co + o) * ho + oy) * wo + ox] +=
                    w[((c * co + o) * k + ky) * k + kx] * x[((b * ci + c) * hi + iy) * wi + ix];
              }
  return y;
}

// Reference bilinear x2 upsampling, align_corners=False (PyTorch's source-index rule).
Vec ref_up2(const Vec& x, size_t B, size_t C, size_t h, size_t w) {
  auto taps = [](size_t o, size_t n, size_t& i0, size_t& i1, double& l1) {
    double src = std::max((double(o) + 0.5) * 0.5 - 0.5, 0.0);
    i0 = size_t(src);
    i1 = i0 + 1 < n ? i0 + 1 : i0;
    l1 = src - double(i0);
  };
  Vec y(B * C * 4 * h * w);
  for (size_t bc = 0; bc < B * C; ++bc)
    for (size_t oy = 0; oy < 2 * h; ++oy)
      for (size_t ox = 0; ox < 2 * w; ++ox) {
        size_t y0, y1, x0, x1;
        double ly, lx;
        taps(oy, h, y0, y1, ly);
        taps(ox, w, x0, x1, lx);
        const double* m = x.data() + bc * h * w;
        y[(bc * 2 * h + oy) * 2 * w + ox] = (1 - ly) * ((1 - lx) * m[y0 * w + x0] + lx * m[y0 * w + x1]) +
                                            ly * ((1 - lx) * m[y1 * w + x0] + lx * m[y1 * w + x1]);
      }
  return y;
}
}  // namespace

TEST(NnLayers, Conv2dStride2AndConv3x3WithBias) {
  Runtime& rt = runtime();
  struct Case {
    size_t ci, co, hi;
    int k, s, p;
    bool bias;
  };
  // Stride-1 convs take the flipped-kernel backward; maps of >= 256 output pixels per frame are
  // written by one GEMM per frame (16 x 16, 18 x 18 with no padding), smaller ones through rows.
  for (Case cs : {Case{3, 4, 8, 4, 2, 1, false}, Case{5, 3, 6, 3, 1, 1, true}, Case{4, 2, 2, 4, 2, 1, false},
                  Case{3, 4, 16, 3, 1, 1, true}, Case{2, 3, 18, 3, 1, 0, true}, Case{2, 3, 7, 5, 1, 2, false}}) {
    const size_t B = 2;
    ParameterStore store(3);
    Conv2d conv(store, "c", cs.ci, cs.co, cs.k, cs.s, cs.p, cs.bias);
    store.allocate(rt);
    const size_t ho = conv.out_size(cs.hi);
    // The input is a channel range of a bigger buffer, the output lands in one too.
    MapTensor xt(rt, B, cs.ci + 2, cs.hi, cs.hi), yt(rt, B, cs.co + 1, ho, ho), dyt(rt, B, cs.co, ho, ho),
        dxt(rt, B, cs.ci, cs.hi, cs.hi);
    const MapView x = xt.view().channels(1, cs.ci), y = yt.view().channels(1, cs.co);
    std::vector<float> xv = random_floats(B * cs.ci * cs.hi * cs.hi, 20);
    upload(rt, x, xv);
    conv.forward(rt, x, y);
    std::vector<float> p = store.get(rt);
    const size_t wo = conv.weight_offset(), wn = cs.co * cs.ci * cs.k * cs.k;
    Vec wv(p.begin() + wo, p.begin() + wo + wn), bv;
    if (cs.bias) {
      size_t bo = store.entry("c.bias").offset;
      bv.assign(p.begin() + bo, p.begin() + bo + cs.co);
    }
    auto fx = [&](const Vec& xx) { return ref_conv(xx, wv, bv, B, cs.ci, cs.hi, cs.hi, cs.co, cs.k, cs.s, cs.p); };
    expect_close(download(rt, y), fx(to_d(xv)), 1e-5, "conv forward");
    std::vector<float> rv = random_floats(B * cs.co * ho * ho, 21);
    upload(rt, dyt.view(), rv);
    const MapView dx = dxt.view();
    conv.backward(rt, x, dyt.view(), &dx);
    const std::vector<float> dx1 = download(rt, dx);
    check_fd(fx, to_d(xv), to_d(rv), dx1, 1e-3);
    std::vector<float> g = store.get_grads(rt);
    // accumulate_dx adds the same gradient again (the weight gradients accumulate too; g is taken).
    conv.backward(rt, x, dyt.view(), &dx, true);
    const std::vector<float> dx2 = download(rt, dx);
    for (size_t i = 0; i < dx1.size(); ++i) ASSERT_NEAR(dx2[i], 2 * dx1[i], 1e-5 * (1 + std::fabs(dx1[i]))) << i;
    Vec wb = wv;
    std::vector<float> gw(g.begin() + wo, g.begin() + wo + wn);
    if (cs.bias) {
      wb.insert(wb.end(), bv.begin(), bv.end());
      size_t bo = store.entry("c.bias").offset;
      gw.insert(gw.end(), g.begin() + bo, g.begin() + bo + cs.co);
    }
    auto fw = [&](const Vec& pp) {
      Vec ww(pp.begin(), pp.begin() + wn), bb(pp.begin() + wn, pp.end());
      return ref_conv(to_d(xv), ww, bb, B, cs.ci, cs.hi, cs.hi, cs.co, cs.k, cs.s, cs.p);
    };
    check_fd(fw, wb, to_d(rv), gw, 1e-3);
  }
}

TEST(NnLayers, ConvTranspose2d) {
  Runtime& rt = runtime();
  const size_t B = 2, ci = 4, co = 3, hi = 4;
  ParameterStore store(4);
  ConvTranspose2d up(store, "u", ci, co, 4, 2, 1, false);
  store.allocate(rt);
  const size_t ho = up.out_size(hi);
  ASSERT_EQ(ho, 2 * hi);
  MapTensor x(rt, B, ci, hi, hi), y(rt, B, co, ho, ho), dy(rt, B, co, ho, ho), dx(rt, B, ci, hi, hi);
  std::vector<float> xv = random_floats(B * ci * hi * hi, 22);
  upload(rt, x.view(), xv);
  up.forward(rt, x.view(), y.view());
  std::vector<float> p = store.get(rt);
  const size_t wo = up.weight_offset(), wn = ci * co * 16;
  Vec wv(p.begin() + wo, p.begin() + wo + wn);
  auto fx = [&](const Vec& xx) { return ref_convt(xx, wv, B, ci, hi, hi, co, 4, 2, 1); };
  expect_close(download(rt, y.view()), fx(to_d(xv)), 1e-5, "convT forward");
  std::vector<float> rv = random_floats(B * co * ho * ho, 23);
  upload(rt, dy.view(), rv);
  const MapView dxv = dx.view();
  up.backward(rt, x.view(), dy.view(), &dxv);
  check_fd(fx, to_d(xv), to_d(rv), download(rt, dxv), 1e-3);
  std::vector<float> g = store.get_grads(rt);
  auto fw = [&](const Vec& ww) { return ref_convt(to_d(xv), ww, B, ci, hi, hi, co, 4, 2, 1); };
  check_fd(fw, wv, to_d(rv), std::vector<float>(g.begin() + wo, g.begin() + wo + wn), 1e-3);
}

TEST(NnLayers, BilinearUpsample2) {
  Runtime& rt = runtime();
  // A non-square map, single-pixel axes (both border rules at once) and a map of one channel range of a
  // bigger buffer; the backward checked by finite differences and in accumulate mode.
  struct Case {
    size_t h, w;
  };
  for (Case cs : {Case{5, 4}, Case{1, 3}, Case{2, 1}, Case{3, 21}}) {  // w = 21: the 8-wide interior path
    const size_t B = 2, C = 3, h = cs.h, w = cs.w;
    MapTensor xt(rt, B, C + 1, h, w), y(rt, B, C, 2 * h, 2 * w), dy(rt, B, C, 2 * h, 2 * w), dxt(rt, B, C + 2, h, w);
    const MapView x = xt.view().channels(1, C), dx = dxt.view().channels(2, C);
    std::vector<float> xv = random_floats(B * C * h * w, 24);
    upload(rt, x, xv);
    upsample2_forward(rt, x, y.view());
    auto f = [&](const Vec& xx) { return ref_up2(xx, B, C, h, w); };
    expect_close(download(rt, y.view()), f(to_d(xv)), 1e-6, "upsample forward");
    std::vector<float> rv = random_floats(B * C * 4 * h * w, 25);
    upload(rt, dy.view(), rv);
    upsample2_backward(rt, dy.view(), dx);
    const std::vector<float> g1 = download(rt, dx);
    check_fd(f, to_d(xv), to_d(rv), g1, 1e-3, 200);
    upsample2_backward(rt, dy.view(), dx, true);
    const std::vector<float> g2 = download(rt, dx);
    for (size_t i = 0; i < g1.size(); ++i) ASSERT_NEAR(g2[i], 2 * g1[i], 1e-5) << i;
  }
}

TEST(NnLayers, GridSampleAlignCornersZeroPadding) {
  Runtime& rt = runtime();
  const size_t M = 2, C = 18, H = 6, W = 7, N = 60, F = 2;  // 2 maps, 2 frames of 60 points, 2 channel blocks
  MapTensor map(rt, M, C, H, W), dmap(rt, M, C, H, W);
  std::vector<float> mv = random_floats(M * C * H * W, 26);
  upload(rt, map.view(), mv);
  std::vector<float> uvv = random_floats(2 * N * F, 27, -1.15f, 1.15f);  // some outside [-1, 1]
  uvv[0] = -1.f, uvv[N * F] = -1.f;                                      // exact corners
  uvv[1] = 1.f, uvv[N * F + 1] = 1.f;
  PointTensor out(rt, C, N * F), dout(rt, C, N * F);
  const std::vector<int> frame_map = {1, 0};
  GridSampler gs(rt, frame_map, N, uvv);
  gs.forward(rt, map.view(), out.view());
  auto f = [&](const Vec& mm) {
    Vec o(C * N * F, 0.0);
    for (size_t j = 0; j < N * F; ++j) {
      double px = (uvv[j] + 1) / 2 * (W - 1), py = (uvv[N * F + j] + 1) / 2 * (H - 1);
      long x0 = long(std::floor(px)), y0 = long(std::floor(py));
      double fx = px - x0, fy = py - y0;
      size_t m = size_t(frame_map[j / N]);
      for (int k = 0; k < 4; ++k) {
        long xx = x0 + (k & 1), yy = y0 + (k >> 1);
        if (xx < 0 || yy < 0 || xx >= long(W) || yy >= long(H)) continue;
        double wt = ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
        for (size_t c = 0; c < C; ++c) o[c * N * F + j] += wt * mm[((m * C + c) * H + yy) * W + xx];
      }
    }
    return o;
  };
  expect_close(out.download(rt), f(to_d(mv)), 1e-5, "grid_sample forward");
  std::vector<float> rv = random_floats(C * N * F, 28);
  dout.upload(rt, rv);
  gs.backward(rt, dmap.view(), dout.view());
  const std::vector<float> g1 = download(rt, dmap.view());
  check_fd(f, to_d(mv), to_d(rv), g1, 1e-3, 400);
  // Same UVs again (the cached gather plan): the gradient accumulates.
  gs.backward(rt, dmap.view(), dout.view());
  const std::vector<float> g2 = download(rt, dmap.view());
  for (size_t i = 0; i < g1.size(); ++i) ASSERT_NEAR(g2[i], 2 * g1[i], 1e-5);
  // New UVs: the plan is rebuilt, forward and backward both follow them.
  uvv = random_floats(2 * N * F, 29, -1.05f, 1.05f);
  gs.set_uv(rt, uvv);
  gs.forward(rt, map.view(), out.view());
  expect_close(out.download(rt), f(to_d(mv)), 1e-5, "grid_sample forward, new UVs");
  upload(rt, dmap.view(), std::vector<float>(M * C * H * W, 0.f));
  gs.backward(rt, dmap.view(), dout.view());
  check_fd(f, to_d(mv), to_d(rv), download(rt, dmap.view()), 1e-3, 400);
  // Another map size: the plan follows it (a 1-map, 4 x 5 map for both frames).
  GridSampler gs1(rt, {0, 0}, N, uvv);
  MapTensor small(rt, 1, C, 4, 5), dsmall(rt, 1, C, 4, 5);
  dsmall.buf.fill(rt, 0.f);
  gs1.backward(rt, dmap.view(), dout.view());  // builds the plan for the 2-map 6 x 7 size first
  gs1.backward(rt, dsmall.view(), dout.view());
  std::vector<double> want(C * 4 * 5, 0.0);
  for (size_t j = 0; j < N * F; ++j) {
    double px = (uvv[j] + 1) / 2 * 4, py = (uvv[N * F + j] + 1) / 2 * 3;
    long x0 = long(std::floor(px)), y0 = long(std::floor(py));
    double fx = px - x0, fy = py - y0;
    for (int k = 0; k < 4; ++k) {
      long xx = x0 + (k & 1), yy = y0 + (k >> 1);
      if (xx < 0 || yy < 0 || xx >= 5 || yy >= 4) continue;
      double wt = ((k & 1) ? fx : 1 - fx) * ((k >> 1) ? fy : 1 - fy);
      for (size_t c = 0; c < C; ++c) want[(c * 4 + yy) * 5 + xx] += wt * rv[c * N * F + j];
    }
  }
  expect_close(download(rt, dsmall.view()), want, 1e-4, "grid_sample backward, second map size");
  // Bad frame maps and sizes are errors, not crashes.
  EXPECT_THROW(GridSampler(rt, {0, 5}, N, uvv).forward(rt, map.view(), out.view()), skirt::Error);
  EXPECT_THROW(GridSampler(rt, {0}, N, uvv), skirt::Error);  // 2 frames of UVs, 1 frame
  EXPECT_THROW(gs.set_uv(rt, std::vector<float>(3)), skirt::Error);
  EXPECT_THROW(gs.forward(rt, map.view(), PointView{out.buf.mem(), 0, C, N, out.ld}), skirt::Error);  // N < 2N UVs
}

TEST(NnOptim, AdamMatchesPyTorchFormulaWithGroups) {
  Runtime& rt = runtime();
  ParameterStore store;
  size_t a = store.add("net.w", 37, kGroupNetwork), b = store.add("codes", 20, kGroupCodes);
  size_t c = store.add("net.w2", 5, kGroupNetwork);
  size_t d = store.add("codes.big", 1000 + 3, kGroupCodes);  // many 16-wide work-items and a tail
  store.init_normal(a, 37, 1.f);
  store.init_normal(b, 20, 1.f);
  store.init_normal(c, 5, 1.f);
  store.init_normal(d, 1003, 1.f);
  store.allocate(rt);
  Adam adam(rt, store);
  std::vector<double> p = to_d(store.get(rt)), m(p.size(), 0), v(p.size(), 0);
  for (int t = 1; t <= 3; ++t) {
    std::vector<float> g = random_floats(p.size(), 30 + t);
    store.set_grads(rt, g);
    adam.set_lr_scale(t == 3 ? 0.25f : 1.f);  // a schedule's factor multiplies every group's rate
    adam.step(rt);
    for (const auto& e : store.entries()) {
      double lr = (e.group == kGroupCodes ? 5e-4 : 3e-4) * (t == 3 ? 0.25 : 1.0);
      for (size_t i = e.offset; i < e.offset + e.count; ++i) {
        m[i] = 0.9 * m[i] + 0.1 * g[i];
        v[i] = 0.999 * v[i] + 0.001 * double(g[i]) * g[i];
        double bc1 = 1 - std::pow(0.9, t), bc2 = 1 - std::pow(0.999, t);
        p[i] -= lr / bc1 * m[i] / (std::sqrt(v[i]) / std::sqrt(bc2) + 1e-8);
      }
    }
  }
  std::vector<float> got = store.get(rt);
  for (const auto& e : store.entries())
    for (size_t i = e.offset; i < e.offset + e.count; ++i) ASSERT_NEAR(got[i], p[i], 1e-6) << e.name;
  // A step that zeroes the gradients as it reads them: the same update, and every gradient zero after
  // it, a frozen group's (no update) included.
  AdamOptions frozen;
  frozen.lr[kGroupCodes] = 0.f;
  Adam a2(rt, store, frozen), a3(rt, store, frozen);
  const std::vector<float> p0 = store.get(rt), g = random_floats(store.n_params(), 40);
  store.set_grads(rt, g);
  a2.step(rt);
  const std::vector<float> want = store.get(rt);
  store.set(rt, p0);
  a3.step(rt, /*zero_grads=*/true);
  EXPECT_EQ(store.get(rt), want);
  for (float x : store.get_grads(rt)) ASSERT_EQ(x, 0.f);
  for (const auto& e : store.entries())
    if (e.group == kGroupCodes)
      for (size_t i = e.offset; i < e.offset + e.count; ++i) ASSERT_EQ(want[i], p0[i]) << e.name << " is frozen";
}

TEST(NnParams, StoreLayoutGetSetAndErrors) {
  Runtime& rt = runtime();
  ParameterStore store;
  size_t a = store.add("a", 3), b = store.add("b", 5);
  EXPECT_EQ(a, 0u);
  EXPECT_EQ(b % 16, 0u);
  store.allocate(rt);
  EXPECT_EQ(store.n_params(), b + 5);
  std::vector<float> v(store.n_params(), 2.5f);
  store.set(rt, v);
  EXPECT_EQ(store.get(rt), v);
  EXPECT_THROW(store.set(rt, std::vector<float>(3)), skirt::Error);
  EXPECT_THROW(store.add("late", 1), skirt::Error);
  EXPECT_THROW(store.entry("missing"), skirt::Error);
}
