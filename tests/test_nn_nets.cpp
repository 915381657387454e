// test_nn_nets.cpp: the assembled networks. The shape decoder and the LBS network are checked
// against double-precision host re-implementations (forward, and their backward against central
// finite differences of those, tolerance 2e-3 * max(1, max |fd|)); a small decoder with BN + Softplus
// fits a known 3-D function; the UNet's output shapes, and that every parameter tensor receives a
// nonzero gradient.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <vector>

#include "fd_check.hpp"
#include "nn/adam.hpp"
#include "nn/lbs_net.hpp"
#include "nn/shape_decoder.hpp"
#include "nn/unet.hpp"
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

// Host reference pieces on row-major [c][n] matrices.
struct Ref {
  const ParameterStore& store;
  size_t n;
  Vec linear(const Vec& p, const std::string& name, const Vec& x, size_t in_rows, size_t out) const {
    size_t wo = store.entry(name + ".weight").offset, bo = store.entry(name + ".bias").offset;
    Vec y(out * n);
    for (size_t o = 0; o < out; ++o)
      for (size_t j = 0; j < n; ++j) {
        double s = p[bo + o];
        for (size_t k = 0; k < in_rows; ++k) s += p[wo + k * out + o] * x[k * n + j];
        y[o * n + j] = s;
      }
    return y;
  }
  // Training-mode BatchNorm1d (affine) followed by Softplus(beta, 20).
  Vec bn_softplus(const Vec& p, const std::string& name, const Vec& x, size_t c, double beta) const {
    size_t go = store.entry(name + ".weight").offset, bo = store.entry(name + ".bias").offset;
    Vec y(x.size());
    for (size_t r = 0; r < c; ++r) {
      double m = 0, v = 0;
      for (size_t j = 0; j < n; ++j) m += x[r * n + j];
      m /= n;
      for (size_t j = 0; j < n; ++j) v += (x[r * n + j] - m) * (x[r * n + j] - m);
      v /= n;
      for (size_t j = 0; j < n; ++j) {
        double z = p[go + r] * (x[r * n + j] - m) / std::sqrt(v + 1e-5) + p[bo + r];
        y[r * n + j] = beta * z > 20 ? z : std::log1p(std::exp(beta * z)) / beta;
      }
    }
    return y;
  }
  static Vec cat(const Vec& a, const Vec& b) {
    Vec c = a;
    c.insert(c.end(), b.begin(), b.end());
    return c;
  }
};

}  // namespace

TEST(NnNets, ShapeDecoderMatchesReferenceForwardAndBackward) {
  Runtime& rt = runtime();
  ShapeDecoderConfig cfg;
  cfg.in_channels = 5;
  cfg.width = 16;
  const size_t n = 96;
  ParameterStore store(5);
  ShapeDecoder dec(store, cfg, "dec");
  store.allocate(rt);
  ASSERT_EQ(dec.input_rows(), 16u);
  dec.resize(rt, n);
  const size_t in_pad = dec.input_rows(), w = cfg.width;
  std::vector<float> xv = random_floats(in_pad * n, 40);
  for (size_t k = cfg.in_channels; k < in_pad; ++k)
    for (size_t j = 0; j < n; ++j) xv[k * n + j] = 0.f;
  upload(rt, dec.input(), xv);
  dec.forward(rt, true);
  Ref ref{store, n};
  const double beta = cfg.softplus_beta;
  auto f = [&](const Vec& x, const Vec& p) {
    auto hid = [&](const std::string& l, const std::string& b, const Vec& in, size_t rows) {
      return ref.bn_softplus(p, "dec." + b, ref.linear(p, "dec." + l, in, rows, w), w, beta);
    };
    Vec h1 = hid("conv1", "bn1", x, in_pad), h2 = hid("conv2", "bn2", h1, w), h3 = hid("conv3", "bn3", h2, w);
    Vec h4 = hid("conv4", "bn4", h3, w), h5 = hid("conv5", "bn5", Ref::cat(x, h4), in_pad + w);
    Vec h7 = hid("conv7", "bn7", hid("conv6", "bn6", h5, w), w);
    Vec h7n = hid("conv7N", "bn7N", hid("conv6N", "bn6N", h5, w), w);
    return Ref::cat(ref.linear(p, "dec.conv8", h7, w, 3), ref.linear(p, "dec.conv8N", h7n, w, 3));
  };
  const Vec xd = to_d(xv), pd = to_d(store.get(rt));
  Vec want = f(xd, pd);
  std::vector<float> got = download(rt, dec.coord());
  std::vector<float> gn = download(rt, dec.normal());
  got.insert(got.end(), gn.begin(), gn.end());
  const double scale = std::max(1.0, max_abs(want));
  for (size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], want[i], 2e-4 * scale) << i;
  // Backward from random output gradients.
  std::vector<float> r = random_floats(6 * n, 41);
  PointTensor dc(rt, 3, n), dn(rt, 3, n);
  dc.upload(rt, std::vector<float>(r.begin(), r.begin() + 3 * n));
  dn.upload(rt, std::vector<float>(r.begin() + 3 * n, r.end()));
  dec.backward(rt, dc.view(), dn.view(), true);
  check_fd([&](const Vec& x) { return f(x, pd); }, xd, to_d(r), download(rt, dec.input_grad()), 1e-5, 40, 1);
  check_fd([&](const Vec& p) { return f(xd, p); }, pd, to_d(r), store.get_grads(rt), 1e-5, 60, 2);
  // Eval mode runs and differs from train mode only through the statistics (finite output).
  dec.forward(rt, false);
  for (float v : download(rt, dec.coord())) ASSERT_TRUE(std::isfinite(v));
}

TEST(NnNets, SmallDecoderWithBatchNormSoftplusFitsA3dFunction) {
  Runtime& rt = runtime();
  ShapeDecoderConfig cfg;
  cfg.in_channels = 3;
  cfg.width = 32;
  const size_t n = 512;
  ParameterStore store(6);
  ShapeDecoder dec(store, cfg, "dec");
  store.allocate(rt);
  dec.resize(rt, n);
  std::vector<float> x = random_floats(3 * n, 42, -1.f, 1.f), xin(dec.input_rows() * n, 0.f);
  std::copy(x.begin(), x.end(), xin.begin());
  upload(rt, dec.input(), xin);
  // Targets: coordinate head g(x), normal head h(x).
  std::vector<float> t(6 * n);
  for (size_t j = 0; j < n; ++j) {
    float a = x[j], b = x[n + j], c = x[2 * n + j];
    t[0 * n + j] = std::sin(2 * a) * std::cos(b);
    t[1 * n + j] = a * c;
    t[2 * n + j] = 0.5f * (b * b - c);
    t[3 * n + j] = std::cos(a + c);
    t[4 * n + j] = std::sin(b) * c;
    t[5 * n + j] = a * b;
  }
  AdamOptions opt;
  opt.lr[kGroupNetwork] = 5e-3f;
  Adam adam(rt, store, opt);
  PointTensor dc(rt, 3, n), dn(rt, 3, n);
  auto loss_and_grad = [&](bool set_grad) {
    std::vector<float> o = download(rt, dec.coord()), on = download(rt, dec.normal());
    o.insert(o.end(), on.begin(), on.end());
    double l = 0;
    std::vector<float> g(6 * n);
    for (size_t i = 0; i < 6 * n; ++i) {
      double d = o[i] - t[i];
      l += d * d;
      g[i] = float(2 * d / (6.0 * n));
    }
    if (set_grad) {
      dc.upload(rt, std::vector<float>(g.begin(), g.begin() + 3 * n));
      dn.upload(rt, std::vector<float>(g.begin() + 3 * n, g.end()));
    }
    return l / (6.0 * n);
  };
  dec.forward(rt, true);
  const double initial = loss_and_grad(false);
  double loss = initial;
  for (int step = 0; step < 250; ++step) {
    dec.forward(rt, true);
    loss = loss_and_grad(true);
    store.zero_grad(rt);
    dec.backward(rt, dc.view(), dn.view(), false);
    adam.step(rt);
  }
  std::printf("decoder fit: initial loss %.4g, after 250 steps %.4g\n", initial, loss);
  // The targets have variance ~0.2; the fit must explain almost all of it.
  EXPECT_LT(loss, 2e-3) << "initial loss " << initial;
  EXPECT_LT(loss, 0.05 * initial);
  // Eval mode (running statistics) also fits, more loosely: running stats lag the last updates.
  dec.forward(rt, false);
  EXPECT_LT(loss_and_grad(false), 5e-2);
}

// The LBS network against a double reference, forward and finite-difference gradients; with `prior`, a
// fixed row of log-weights added to the logits (its gradient is not taken: it is a constant). `dims`: 2
// for the query UV (the released code), 3 for a 3-D body point (fine.lbs_body_point, the paper). With
// `pin` the logits are first scaled by a per-point freedom (0: the prior's weights exactly, 1: free).
void check_lbs_net(bool prior, size_t dims = 2, bool pin = false) {
  Runtime& rt = runtime();
  LbsNetConfig cfg;
  cfg.code_channels = 8;
  cfg.width = 32;
  cfg.joints = 5;
  cfg.prior = prior;
  cfg.pin = pin;
  cfg.uv_dims = dims;
  const size_t n = 80;
  ParameterStore store(7);
  LbsNet net(store, cfg, "lbs");
  store.allocate(rt);
  net.resize(rt, n);
  std::vector<float> uv = random_floats(dims * n, 43, -1.f, 1.f), code = random_floats(cfg.code_channels * n, 44);
  upload(rt, net.uv(), uv);
  upload(rt, net.code(), code);
  std::vector<float> logw(cfg.joints * n, 0.f);
  if (prior) {
    logw = random_floats(cfg.joints * n, 47, -6.f, 0.f);
    upload(rt, net.prior(), logw);
  } else {
    EXPECT_THROW(net.prior(), Error);
  }
  std::vector<float> m(n, 1.f);
  if (pin) {
    m = random_floats(n, 48, 0.f, 1.f);
    for (size_t j = 0; j < n; j += 4) m[j] = j % 8 ? 1.f : 0.f;  // pinned and free points among the ramp
    upload(rt, net.freedom(), m);
  } else {
    EXPECT_THROW(net.freedom(), Error);
  }
  net.forward(rt);
  Ref ref{store, n};
  const size_t pe = dims * 13, in = pe + cfg.code_channels, in_pad = net.input_rows(), w = cfg.width;
  auto f = [&](const Vec& cd, const Vec& p) {
    Vec x(in_pad * n, 0.0);
    for (size_t i = 0; i < dims; ++i)
      for (size_t j = 0; j < n; ++j) {
        double v = uv[i * n + j];
        x[i * n + j] = v;
        for (size_t k = 0; k < 6; ++k) {
          x[((1 + 2 * k) * dims + i) * n + j] = std::sin(std::pow(2.0, double(k)) * v);
          x[((2 + 2 * k) * dims + i) * n + j] = std::cos(std::pow(2.0, double(k)) * v);
        }
      }
    std::copy(cd.begin(), cd.end(), x.begin() + pe * n);
    auto lrelu = [](Vec v) {
      for (auto& e : v) e = e > 0 ? e : 0.01 * e;
      return v;
    };
    Vec h1 = lrelu(ref.linear(p, "lbs.fc0", x, in_pad, w));
    Vec h2 = lrelu(ref.linear(p, "lbs.fc1", h1, w, w));
    Vec h3 = lrelu(ref.linear(p, "lbs.fc2", Ref::cat(h2, x), w + in_pad, w));
    Vec lg = ref.linear(p, "lbs.fc3", h3, w, cfg.joints), y(lg.size());
    for (size_t i = 0; i < lg.size(); ++i) lg[i] = m[i % n] * lg[i] + logw[i];
    for (size_t j = 0; j < n; ++j) {
      double mx = -1e300, s = 0;
      for (size_t r = 0; r < cfg.joints; ++r) mx = std::max(mx, lg[r * n + j]);
      for (size_t r = 0; r < cfg.joints; ++r) s += std::exp(lg[r * n + j] - mx);
      for (size_t r = 0; r < cfg.joints; ++r) y[r * n + j] = std::exp(lg[r * n + j] - mx) / s;
    }
    return y;
  };
  (void)in;
  const Vec cd = to_d(code), pd = to_d(store.get(rt));
  Vec want = f(cd, pd);
  std::vector<float> got = download(rt, net.weights());
  for (size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], want[i], 1e-5) << i;
  for (size_t j = 0; j < n; ++j) {
    double s = 0, sp = 0;
    for (size_t r = 0; r < cfg.joints; ++r) s += got[r * n + j], sp += std::exp(double(logw[r * n + j]));
    ASSERT_NEAR(s, 1.0, 1e-5);
    if (m[j] == 0.f)  // a pinned point has the prior's weights, whatever the network says
      for (size_t r = 0; r < cfg.joints; ++r) ASSERT_NEAR(got[r * n + j], std::exp(logw[r * n + j]) / sp, 1e-6);
  }
  // Init N(0, 0.02) with zero bias.
  std::vector<float> p = store.get(rt);
  const auto& b = store.entry("lbs.fc1.bias");
  for (size_t i = 0; i < b.count; ++i) ASSERT_EQ(p[b.offset + i], 0.f);
  std::vector<float> r = random_floats(cfg.joints * n, 45);
  PointTensor dw(rt, cfg.joints, n);
  dw.upload(rt, r);
  net.backward(rt, dw.view());
  check_fd([&](const Vec& c) { return f(c, pd); }, cd, to_d(r), download(rt, net.code_grad()), 1e-5, 40, 3);
  const std::vector<float> grads = store.get_grads(rt);
  check_fd([&](const Vec& pp) { return f(cd, pp); }, pd, to_d(r), grads, 1e-5, 60, 4);
  // Without the input gradient (fine.lbs_code_grad 0, the warm-up) the parameter gradients are the same.
  store.zero_grad(rt);
  net.backward(rt, dw.view(), /*input_grad=*/false);
  const std::vector<float> grads2 = store.get_grads(rt);
  for (size_t i = 0; i < grads.size(); ++i) ASSERT_FLOAT_EQ(grads2[i], grads[i]) << i;
}

TEST(NnNets, LbsNetMatchesReference) { check_lbs_net(false); }
TEST(NnNets, LbsNetWithPriorMatchesReference) { check_lbs_net(true); }
TEST(NnNets, LbsNetOnA3dPointMatchesReference) { check_lbs_net(true, 3); }
TEST(NnNets, LbsNetPinnedToItsPriorMatchesReference) { check_lbs_net(true, 2, true); }
TEST(NnNets, LbsNetRefusesAPinWithoutPrior) {
  ParameterStore store(7);
  LbsNetConfig cfg;
  cfg.pin = true;
  EXPECT_THROW(LbsNet(store, cfg, "lbs"), Error);
}

TEST(NnNets, UNetShapesAndGradientsReachEveryParameter) {
  Runtime& rt = runtime();
  UNetConfig cfg;
  cfg.nf = 4;
  cfg.out_channels = 8;
  cfg.size = 128;
  ParameterStore store(8);
  UNet unet(store, cfg, "unet");
  store.allocate(rt);
  const size_t B = 2;
  unet.resize(rt, B);
  MapView x = unet.input();
  ASSERT_EQ(x.c, 3u);
  ASSERT_EQ(x.h, 128u);
  upload(rt, x, random_floats(B * 3 * 128 * 128, 46));
  unet.forward(rt, true);
  MapView y = unet.output();
  EXPECT_EQ(y.b, B);
  EXPECT_EQ(y.c, 8u);
  EXPECT_EQ(y.h, 128u);
  EXPECT_EQ(y.w, 128u);
  std::vector<float> out = download(rt, y);
  double s = 0;
  for (float v : out) {
    ASSERT_TRUE(std::isfinite(v));
    s += std::fabs(v);
  }
  EXPECT_GT(s, 0.0);
  MapTensor dy(rt, B, 8, 128, 128);
  upload(rt, dy.view(), random_floats(B * 8 * 128 * 128, 47));
  unet.backward(rt, dy.view());
  std::vector<float> g = store.get_grads(rt);
  size_t tensors = 0;
  for (const auto& e : store.entries()) {
    double m = 0;
    for (size_t i = e.offset; i < e.offset + e.count; ++i) {
      ASSERT_TRUE(std::isfinite(g[i])) << e.name;
      m = std::max(m, double(std::fabs(g[i])));
    }
    // The biases of the 3x3 convs before a training-mode BN are folded into its mean: their gradient
    // is exactly zero (it was rounding noise when they were added and subtracted again).
    const bool folded =
        e.name.find("upconvC5.bias") != std::string::npos || e.name.find("upconvC6.bias") != std::string::npos;
    if (folded)
      EXPECT_EQ(m, 0.0) << e.name;
    else
      EXPECT_GT(m, 0.0) << "no gradient reaches " << e.name;
    ++tensors;
  }
  // 7 down convs + 4 transposed convs + 3 (weight + bias) 3x3 convs; BN is affine=False.
  EXPECT_EQ(tensors, 7u + 4u + 6u);
  // Eval mode uses running statistics and still produces finite output.
  unet.forward(rt, false);
  for (float v : download(rt, unet.output())) ASSERT_TRUE(std::isfinite(v));
}
