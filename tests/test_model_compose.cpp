// test_model_compose.cpp: the composition kernels against the CPU reference (forward) and central
// finite differences of that reference (backward), including the layout bridges.
#include <gtest/gtest.h>

#include <cmath>

#include "model/compose.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;
using namespace skirt::model;

namespace {

struct Problem {
  unsigned Q = 37, frames = 2, J = 5, gpad = 40, ld = 128;
  std::vector<float> A, w, base, r, nh, bhat, b;
  Problem() {
    A = test::random_floats(frames * J * 12, 1, -1, 1);
    // Near-rotations: identity plus noise, so normals stay well-conditioned.
    for (unsigned f = 0; f < frames; ++f)
      for (unsigned k = 0; k < J; ++k)
        for (int a = 0; a < 3; ++a) A[(f * J + k) * 12 + 4 * a + a] += 1.5f;
    w = test::random_floats(frames * J * Q, 2, 0.05f, 1.f);  // per-frame weights, [f][J][Q] (fs = J*Q, cs = Q)
    base = test::random_floats(3 * Q, 3);                    // shared: fs = 0, cs = Q
    r = test::random_floats(3 * ld, 4);
    nh = test::random_floats(3 * ld, 5);
    bhat = test::random_floats(3 * Q, 6);
    b = test::random_floats(frames * 3 * Q, 7);
  }
  ComposeHost host() const {
    return {Q, frames, J,        ld,        gpad, 0.02f,       A.data(), w.data(), J * Q,    Q,     base.data(),
            0, Q,      r.data(), nh.data(), true, bhat.data(), 0,        Q,        b.data(), 3 * Q, Q};
  }
};

}  // namespace

TEST(Compose, ForwardMatchesCpuReference) {
  Runtime& rt = test::runtime();
  Problem p;
  Buffer A = Buffer::from(rt, p.A), w = Buffer::from(rt, p.w), base = Buffer::from(rt, p.base),
         r = Buffer::from(rt, p.r), nh = Buffer::from(rt, p.nh), bhat = Buffer::from(rt, p.bhat),
         b = Buffer::from(rt, p.b);
  const size_t g = p.frames * 3 * p.gpad;
  Buffer x(rt, g * 4), n(rt, g * 4), d(rt, g * 4), e(rt, g * 4), wg(rt, p.frames * p.J * p.gpad * 4);
  ComposeArgs a;
  a.Q = p.Q, a.frames = p.frames, a.J = p.J, a.A = A.mem(), a.w = {w.mem(), p.J * p.Q, p.Q},
  a.base = {base.mem(), 0, p.Q};
  a.r = r.mem(), a.nh = nh.mem(), a.ld = p.ld, a.reproj = true, a.bhat = {bhat.mem(), 0, p.Q},
  a.b = {b.mem(), 3 * p.Q, p.Q};
  a.gpad = p.gpad;
  compose_forward(rt, a, x.mem(), n.mem(), d.mem(), e.mem(), wg.mem());
  std::vector<float> rx, rn, rd, re;
  compose_forward_cpu(p.host(), rx, rn, rd, re);
  const auto gx = x.to_vector(rt), gn = n.to_vector(rt), gd = d.to_vector(rt), ge = e.to_vector(rt),
             gw = wg.to_vector(rt);
  for (unsigned f = 0; f < p.frames; ++f)
    for (unsigned c = 0; c < 3; ++c)
      for (unsigned i = 0; i < p.Q; ++i) {
        const size_t o = (f * 3 + c) * p.gpad + i;
        ASSERT_NEAR(gx[o], rx[o], 1e-5) << f << " " << c << " " << i;
        ASSERT_NEAR(gn[o], rn[o], 1e-5);
        ASSERT_NEAR(gd[o], rd[o], 1e-6);
        ASSERT_NEAR(ge[o], re[o], 1e-5);
      }
  for (unsigned f = 0; f < p.frames; ++f)
    for (unsigned k = 0; k < p.J; ++k)
      for (unsigned i = 0; i < p.Q; ++i) ASSERT_EQ(gw[(f * p.J + k) * p.gpad + i], p.w[(f * p.J + k) * p.Q + i]);
}

// L = sum(gx*x + gn*n + gd*disp + ge*e) + sum(gw * w_geo): its gradients to r, nh and w from the device
// backward against central differences of the CPU forward (double accumulation, fp32 inputs).
TEST(Compose, BackwardMatchesFiniteDifferences) {
  Runtime& rt = test::runtime();
  Problem p;
  const size_t g = p.frames * 3 * p.gpad, gwn = p.frames * p.J * p.gpad;
  const auto cx = test::random_floats(g, 11), cn = test::random_floats(g, 12), cd = test::random_floats(g, 13),
             ce = test::random_floats(g, 14), cw = test::random_floats(gwn, 15);
  auto loss = [&](const Problem& q) {
    std::vector<float> x, n, d, e;
    compose_forward_cpu(q.host(), x, n, d, e);
    double L = 0;
    for (unsigned f = 0; f < q.frames; ++f)
      for (unsigned c = 0; c < 3; ++c)
        for (unsigned i = 0; i < q.Q; ++i) {
          const size_t o = (f * 3 + c) * q.gpad + i;
          L += double(cx[o]) * x[o] + double(cn[o]) * n[o] + double(cd[o]) * d[o] + double(ce[o]) * e[o];
        }
    for (unsigned f = 0; f < q.frames; ++f)
      for (unsigned k = 0; k < q.J; ++k)
        for (unsigned i = 0; i < q.Q; ++i) L += double(cw[(f * q.J + k) * q.gpad + i]) * q.w[(f * q.J + k) * q.Q + i];
    return L;
  };
  Buffer A = Buffer::from(rt, p.A), w = Buffer::from(rt, p.w), base = Buffer::from(rt, p.base),
         r = Buffer::from(rt, p.r), nh = Buffer::from(rt, p.nh), bhat = Buffer::from(rt, p.bhat);
  Buffer dx = Buffer::from(rt, cx), dn = Buffer::from(rt, cn), dd = Buffer::from(rt, cd), de = Buffer::from(rt, ce),
         dwg = Buffer::from(rt, cw);
  Buffer dr(rt, 3 * p.ld * 4), dnh(rt, 3 * p.ld * 4), dw(rt, p.J * p.ld * 4);
  ComposeArgs a;
  a.Q = p.Q, a.frames = p.frames, a.J = p.J, a.A = A.mem(), a.w = {w.mem(), p.J * p.Q, p.Q},
  a.base = {base.mem(), 0, p.Q};
  a.r = r.mem(), a.nh = nh.mem(), a.ld = p.ld, a.reproj = true, a.bhat = {bhat.mem(), 0, p.Q}, a.gpad = p.gpad;
  compose_backward(rt, a, dx.mem(), dn.mem(), dd.mem(), de.mem(), dwg.mem(), dr.mem(), dnh.mem(), dw.mem());
  const auto gr = dr.to_vector(rt), gnh = dnh.to_vector(rt), gw = dw.to_vector(rt);
  const double h = 1e-3;
  double worst = 0;
  auto check = [&](std::vector<float>& v, size_t idx, double analytic) {
    Problem q = p;
    const float orig = v[idx];
    v[idx] = orig + float(h);
    q = p;
    const double lp = loss(q);
    v[idx] = orig - float(h);
    q = p;
    const double lm = loss(q);
    v[idx] = orig;
    const double fd = (lp - lm) / (2 * h);
    worst = std::max(worst, std::abs(fd - analytic) / std::max(1.0, std::abs(fd)));
    EXPECT_NEAR(analytic, fd, 2e-3 * std::max(1.0, std::abs(fd))) << "index " << idx;
  };
  for (unsigned f = 0; f < p.frames; ++f)
    for (unsigned i = 0; i < p.Q; i += 5) {
      const unsigned j = f * p.Q + i;
      for (unsigned c = 0; c < 3; ++c) {
        check(p.r, c * p.ld + j, gr[c * p.ld + j]);
        check(p.nh, c * p.ld + j, gnh[c * p.ld + j]);
      }
      for (unsigned k = 0; k < p.J; ++k) check(p.w, (f * p.J + k) * p.Q + i, gw[k * p.ld + j]);
    }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST(Compose, LayoutBridgesRoundTrip) {
  Runtime& rt = test::runtime();
  const unsigned Q = 50, frames = 3, C = 4, gpad = 64, ld = 256;
  const auto src = test::random_floats(C * Q, 21);  // shared per-query data [C][Q]
  Buffer s = Buffer::from(rt, src), geo(rt, frames * C * gpad * 4), net(rt, (C + 2) * ld * 4);
  geo.fill(rt, -1.f);
  net.fill(rt, -1.f);
  to_geometry(rt, Q, frames, C, {s.mem(), 0, Q}, gpad, geo.mem());
  to_network(rt, Q, frames, C, {s.mem(), 0, Q}, ld, 2, net.mem());
  const auto g = geo.to_vector(rt), n = net.to_vector(rt);
  for (unsigned f = 0; f < frames; ++f)
    for (unsigned c = 0; c < C; ++c)
      for (unsigned i = 0; i < gpad; ++i) {
        ASSERT_EQ(g[(f * C + c) * gpad + i], i < Q ? src[c * Q + i] : -1.f);
        if (i < Q) ASSERT_EQ(n[(2 + c) * ld + f * Q + i], src[c * Q + i]);
      }
  EXPECT_EQ(n[0], -1.f);  // rows before row0 untouched
}

TEST(Compose, InterleavedOutputMatchesCpu) {
  Runtime& rt = test::runtime();
  const unsigned Q = 70, frames = 2, C = 3, gpad = 128, off = 9;
  const auto src = test::random_floats(frames * C * gpad, 22);  // geometry layout [f][C][gpad]
  Buffer s = Buffer::from(rt, src), out(rt, (off + frames * Q * C + 5) * 4);
  out.fill(rt, -1.f);
  to_interleaved(rt, Q, frames, C, {s.mem(), C * gpad, gpad}, off, out.mem());
  const auto o = out.to_vector(rt);
  for (unsigned i = 0; i < off; ++i) ASSERT_EQ(o[i], -1.f);
  for (unsigned f = 0; f < frames; ++f)
    for (unsigned i = 0; i < Q; ++i)
      for (unsigned c = 0; c < C; ++c) ASSERT_EQ(o[off + (f * Q + i) * C + c], src[(f * C + c) * gpad + i]);
  for (unsigned i = off + frames * Q * C; i < o.size(); ++i) ASSERT_EQ(o[i], -1.f);
}
