// test_model_compose.cpp: the composition kernels against the CPU reference (forward) and central
// finite differences of that reference (backward), including the layout bridges; and L_reproj's
// residual, which vanishes at the body's own weights on a body with pose blend shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "body/posing.hpp"
#include "body/procedural_body.hpp"
#include "geometry/point_batch.hpp"
#include "model/compose.hpp"
#include "model/regions.hpp"
#include "model/stage.hpp"
#include "model/subject.hpp"
#include "runtime/buffer.hpp"
#include "runtime/launch.hpp"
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
  // The LBS prior's logits: log(max(v, floor)) against the host's, the floor taking the negative values.
  const float floor = 1e-4f;
  to_network(rt, Q, frames, C, {s.mem(), 0, Q}, ld, 2, net.mem(), floor);
  const auto l = net.to_vector(rt);
  for (unsigned f = 0; f < frames; ++f)
    for (unsigned c = 0; c < C; ++c)
      for (unsigned i = 0; i < Q; ++i)
        ASSERT_NEAR(l[(2 + c) * ld + f * Q + i], std::log(std::max(src[c * Q + i], floor)), 3e-6f) << c << " " << i;
}

// L_reproj's offset gate (loss.reproj_offset): lambda kept where the base point is within the distance of
// its body point, 0 beyond it, padding untouched; a shared base against per-frame body points; with the
// per-query mask (loss.reproj_offset_legs) the exempt queries keep lambda wherever their base point is.
TEST(Compose, OffsetGateMatchesCpu) {
  Runtime& rt = test::runtime();
  const unsigned Q = 90, frames = 3, gpad = 128;
  const float max_offset = 0.05f;
  const auto base = test::random_floats(3 * Q, 41);
  auto dir = test::random_floats(3 * Q * frames, 42), lambda = test::random_floats(frames * gpad, 43);
  std::vector<float> bhat(3 * Q * frames), gated(Q);
  for (unsigned i = 0; i < Q; ++i) gated[i] = i % 4 ? 1.f : 0.f;  // every fourth query exempt
  int near = 0, exempt_far = 0;
  for (unsigned f = 0; f < frames; ++f)
    for (unsigned i = 0; i < Q; ++i) {
      // Offsets of 2 or 8 cm (never at the threshold) along a random direction.
      const float len = (i + f) % 3 ? 0.02f : 0.08f;
      near += len < max_offset;
      exempt_far += len > max_offset && gated[i] == 0.f;
      double n = 0;
      for (unsigned c = 0; c < 3; ++c) n += double(dir[(f * 3 + c) * Q + i]) * dir[(f * 3 + c) * Q + i];
      for (unsigned c = 0; c < 3; ++c)
        bhat[(f * 3 + c) * Q + i] = base[c * Q + i] - float(len * dir[(f * 3 + c) * Q + i] / std::sqrt(n + 1e-12));
    }
  Buffer db = Buffer::from(rt, base), dh = Buffer::from(rt, bhat), dl = Buffer::from(rt, lambda),
         dg = Buffer::from(rt, gated), w(rt, frames * gpad * 4);
  for (const int mode : {0, 1, 2, 3}) {
    const bool with_lambda = mode & 1, with_gated = mode & 2;
    w.fill(rt, -1.f);
    offset_gate(rt, Q, frames, {db.mem(), 0, Q}, {dh.mem(), 3 * Q, Q}, max_offset, with_lambda ? dl.mem() : nullptr,
                with_gated ? dg.mem() : nullptr, gpad, w.mem());
    const auto got = w.to_vector(rt);
    const auto want = offset_gate_cpu(Q, frames, base.data(), 0, Q, bhat.data(), 3 * Q, Q, max_offset,
                                      with_lambda ? lambda.data() : nullptr, with_gated ? gated.data() : nullptr, gpad);
    int ones = 0;
    for (unsigned f = 0; f < frames; ++f)
      for (unsigned i = 0; i < gpad; ++i) {
        if (i >= Q) {
          ASSERT_EQ(got[f * gpad + i], -1.f) << "padding written";
          continue;
        }
        ASSERT_EQ(got[f * gpad + i], want[f * gpad + i]) << "f " << f << " i " << i;
        ones += got[f * gpad + i] != 0.f;
      }
    // the exempt queries far from the body keep their weight
    if (!with_lambda) EXPECT_EQ(ones, near + (with_gated ? exempt_far : 0));
  }
}

// field.body_near: the body's weights within d of the body point, the field's beyond 2 d, linear between.
TEST(FieldAtBase, BodyNearBlend) {
  const int J = 3, Q = 4;
  const float d = 0.03f;
  // Base points offset along x by 0, d, 1.5 d and 3 d from their body points.
  const std::vector<float> bhat = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};
  std::vector<float> base = bhat;
  const float off[Q] = {0.f, d * 0.999f, 1.5f * d, 3.f * d};
  for (int i = 0; i < Q; ++i) base[i] += off[i];
  const std::vector<float> w_body = {1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0};  // [J][Q]: joint 0 everywhere
  std::vector<float> w = {0, 0, 0, 0, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
  body_near_blend(d, J, Q, base.data(), bhat.data(), w_body.data(), w.data());
  const float want0[Q] = {1.f, 1.f, 0.5f, 0.f};  // joint 0's weight per point
  for (int i = 0; i < Q; ++i) {
    EXPECT_NEAR(w[i], want0[i], 1e-5) << "point " << i;
    EXPECT_NEAR(w[Q + i], 0.5f * (1 - want0[i]), 1e-5) << "point " << i;
    EXPECT_NEAR(w[i] + w[Q + i] + w[2 * Q + i], 1.f, 1e-6) << "the weights stay a partition of unity";
  }
  // keep scales the blend (field.body_near_legs 0: 0 on the legs; 2: leg_clarity): 0 keeps the field's.
  std::vector<float> w2 = {0, 0, 0, 0, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f, 0.5f};
  const float keep[Q] = {0.f, 1.f, 0.5f, 1.f};
  body_near_blend(d, J, Q, base.data(), bhat.data(), w_body.data(), w2.data(), keep);
  for (int i = 0; i < Q; ++i) EXPECT_NEAR(w2[i], keep[i] * want0[i], 1e-5) << "point " << i;
}

// field.body_near_legs 2: how clearly a base point belongs to one leg, from its distances to the two
// legs' vertices (here two vertical lines at x = +-0.1).
TEST(FieldAtBase, LegClarity) {
  std::vector<float> legs[2];
  for (int k = 0; k < 50; ++k)
    for (int s = 0; s < 2; ++s) legs[s].insert(legs[s].end(), {s == 0 ? 0.1f : -0.1f, -0.02f * k, 0.f});
  // x of each base point (y -0.5, z 0): on the left line, 4 cm inside it, the middle, near the right;
  // the last is the same spot off the legs.
  const std::vector<float> x = {0.1f, 0.06f, 0.f, -0.09f, 0.f};
  const int Q = static_cast<int>(x.size());
  std::vector<float> base(3 * Q, 0.f);
  for (int i = 0; i < Q; ++i) base[i] = x[i], base[Q + i] = -0.5f;
  const unsigned char on_leg[] = {1, 1, 1, 1, 0};
  const std::vector<float> keep = leg_clarity(Q, base.data(), on_leg, legs);
  ASSERT_EQ(keep.size(), x.size());
  EXPECT_FLOAT_EQ(keep[0], 1.f);  // r = 0
  // 4 cm and 16 cm from the lines: r = 0.25 -> clear.
  EXPECT_FLOAT_EQ(keep[1], 1.f);
  EXPECT_FLOAT_EQ(keep[2], 0.f);  // equidistant: the field's
  EXPECT_FLOAT_EQ(keep[3], 1.f);
  EXPECT_FLOAT_EQ(keep[4], 1.f);  // off the legs
  // Half-way between kLegClear and kLegAmbiguous, r = (0.1 - x) / (0.1 + x) = 0.625 at x = 0.0230769.
  std::vector<float> mid(3, 0.f);
  mid[0] = 0.0230769f, mid[1] = -0.5f;
  const unsigned char one[] = {1};
  EXPECT_NEAR(leg_clarity(1, mid.data(), one, legs)[0], 0.5f, 1e-4);
  // Without the legs' vertices (a body without joint names) nothing is gated.
  const std::vector<float> none[2];
  EXPECT_FLOAT_EQ(leg_clarity(Q, base.data(), on_leg, none)[2], 1.f);
}

// QueryData::on_leg, which body_near_legs reads: the queries whose body weights' dominant joint is a leg's.
TEST(FieldAtBase, OnLegFollowsTheDominantJoint) {
  Runtime& rt = test::runtime();
  const body::BodyModel body = body::make_procedural_body();
  const ModelConfig cfg =
      make_config("quick", "skirt", {{"fine", {{"query_res", 32}}}, {"coarse", {{"query_res", 32}}}});
  const Subject s(rt, body, {}, cfg);
  const QueryData& q = s.fine();
  ASSERT_EQ(q.on_leg.size(), static_cast<size_t>(q.Q));
  int legs = 0;
  for (int i = 0; i < q.Q; ++i) {
    const int jm = dominant_joint(&q.w_body[i], body.num_joints, q.Q);  // Regions.DominantJoint tests it
    ASSERT_EQ(q.on_leg[i] != 0, leg_side(body.joint_names[jm]) != 0) << "query " << i;
    legs += q.on_leg[i];
  }
  // Independently of the weights: the lowest query (a sole; y is up) is on a leg, the highest (the crown) not.
  int lo = 0, hi = 0;
  for (int i = 1; i < q.Q; ++i) {
    if (q.tpos[size_t(q.Q) + i] < q.tpos[size_t(q.Q) + lo]) lo = i;
    if (q.tpos[size_t(q.Q) + i] > q.tpos[size_t(q.Q) + hi]) hi = i;
  }
  EXPECT_EQ(q.on_leg[lo], 1);
  EXPECT_EQ(q.on_leg[hi], 0);
  // The two legs' vertices: both present, on opposite sides of the body's midplane x = 0, below the hips.
  double mean_x[2] = {0, 0};
  for (int s = 0; s < 2; ++s) {
    const auto& v = q.leg_vertices[s];
    ASSERT_GT(v.size(), 300u) << "leg " << s;
    for (size_t k = 0; k < v.size(); k += 3) mean_x[s] += v[k] / double(v.size() / 3);
  }
  EXPECT_LT(mean_x[0] * mean_x[1], 0.0);
  EXPECT_GT(legs, q.Q / 10);  // the legs are a good part of the body's surface
  EXPECT_LT(legs, q.Q / 2);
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

namespace {

// The procedural body, optionally with random small pose blend shapes (as an SMPL-family file has).
body::BodyModel reproj_body(bool pose_blend_shapes) {
  body::ProceduralBodyParams bp;
  bp.target_vertices = 2000;
  body::BodyModel m = body::make_procedural_body(bp);
  if (pose_blend_shapes) {
    m.num_pose_basis = 9 * (m.num_joints - 1);
    m.posedirs = test::random_floats(static_cast<size_t>(m.num_vertices) * 3 * m.num_pose_basis, 41, -0.01f, 0.01f);
  }
  return m;
}

ModelConfig reproj_config() {
  ModelConfig c;
  c.coarse.query_res = c.fine.query_res = 32;
  c.fine.posmap_res = 32;
  return c;
}

struct ReprojFrames {
  int F = 3;
  std::vector<float> poses, trans;
  ReprojFrames(int J) {
    poses = test::random_floats(static_cast<size_t>(F) * J * 3, 42, -0.5f, 0.5f);
    trans = test::random_floats(static_cast<size_t>(F) * 3, 43, -0.2f, 0.2f);
  }
};

// max over frames and queries of |T'(w_body)[bhat; 1] - b| from compose_forward.
float max_reproj_residual(Runtime& rt, const QueryData& q, const PosedFrames& posed, int F, int J, Strided bhat) {
  const unsigned Q = static_cast<unsigned>(q.Q), gpad = static_cast<unsigned>(round_up(Q, geometry::kPointPad));
  const unsigned ld = F * Q;
  Buffer r = Buffer::from(rt, std::vector<float>(3 * ld, 0.f)), nh = Buffer::from(rt, std::vector<float>(3 * ld, 1.f));
  const size_t g = static_cast<size_t>(F) * 3 * gpad;
  Buffer x(rt, g * 4), n(rt, g * 4), d(rt, g * 4), e(rt, g * 4);
  ComposeArgs a;
  a.Q = Q, a.frames = F, a.J = J, a.A = posed.A.mem(), a.w = {q.d_w_body.mem(), 0, Q}, a.base = {q.d_bhat.mem(), 0, Q};
  a.r = r.mem(), a.nh = nh.mem(), a.ld = ld, a.reproj = true, a.bhat = bhat, a.b = {posed.b_fine.mem(), 3 * Q, Q};
  a.gpad = gpad;
  compose_forward(rt, a, x.mem(), n.mem(), d.mem(), e.mem(), nullptr);
  const auto ge = e.to_vector(rt);
  float worst = 0.f;
  for (int f = 0; f < F; ++f)
    for (unsigned i = 0; i < Q; ++i) {
      double s = 0;
      for (int c = 0; c < 3; ++c) s += double(ge[(f * 3 + c) * gpad + i]) * ge[(f * 3 + c) * gpad + i];
      worst = std::max(worst, static_cast<float>(std::sqrt(s)));
    }
  return worst;
}

}  // namespace

// Queries on mesh vertices (one-hot barycentrics), where the identity T'(w_body)[b-hat; 1] = b is exact.
// Inside a face it holds only up to the interpolation error of LBS (weights and points are
// interpolated separately, in the reference too): millimetres on this coarse 2,000-vertex body.
body::QuerySet vertex_queries(const body::BodyModel& m) {
  std::vector<int> face;
  std::vector<float> bary;
  for (int f = 0; f < m.num_faces(); f += 3) {
    face.push_back(f);
    for (int k = 0; k < 3; ++k) bary.push_back(k == f / 3 % 3 ? 1.f : 0.f);
  }
  return body::make_query_set_at(m, face, bary);
}

// The reference's b-hat is the zero-pose body with shape and pose blend shapes of each frame, so the
// residual is zero at the body's weights. The old shared b-hat (shaped body only) is not.
TEST(Reproj, ResidualVanishesAtBodyWeightsWithPoseBlendShapes) {
  Runtime& rt = test::runtime();
  const body::BodyModel m = reproj_body(true);
  const ModelConfig cfg = reproj_config();
  Subject s(rt, m, {}, cfg);
  const int J = m.num_joints;
  const ReprojFrames fr(J);
  // At the UV-grid queries the stored b-hat is the CPU zero-pose body interpolated there.
  {
    const QueryData& q = s.fine();
    ASSERT_GE(q.Q, 100);
    const PosedFrames posed = pose_frames(rt, s, fr.poses, fr.trans, fr.F, false, true);
    ASSERT_TRUE(static_cast<bool>(posed.bhat_fine));
    body::PoseBatch pb;
    pb.frames = fr.F, pb.poses = fr.poses, pb.trans = fr.trans;
    const std::vector<float> rest = body::rest_vertices_cpu(m, pb);
    const auto ref = body::interpolate_cpu(m.faces, rest.data(), m.num_vertices, 3, fr.F, q.set.face, q.set.bary,
                                           false);   // [f][Q][3]
    const auto got = posed.bhat_fine.to_vector(rt);  // [f][3][Q]
    float worst = 0.f;
    for (int f = 0; f < fr.F; ++f)
      for (int i = 0; i < q.Q; ++i)
        for (int c = 0; c < 3; ++c)
          worst = std::max(worst, std::fabs(got[(static_cast<size_t>(f) * 3 + c) * q.Q + i] -
                                            ref[(static_cast<size_t>(f) * q.Q + i) * 3 + c]));
    EXPECT_LT(worst, 1e-6f);
  }
  s.set_fine_queries(rt, vertex_queries(m));
  const QueryData& q = s.fine();
  const unsigned Q = static_cast<unsigned>(q.Q);
  const PosedFrames posed = pose_frames(rt, s, fr.poses, fr.trans, fr.F, false, true);
  const float per_frame = max_reproj_residual(rt, q, posed, fr.F, J, {posed.bhat_fine.mem(), 3 * Q, Q});
  // The shared b-hat without pose blend shapes leaves a residual of the blend shapes' size (about 1 cm).
  const float shared = max_reproj_residual(rt, q, posed, fr.F, J, {q.d_bhat.mem(), 0, Q});
  EXPECT_LT(per_frame, 1e-5f);
  EXPECT_GT(shared, 3e-3f);
  RecordProperty("max_residual_per_frame_bhat", testing::PrintToString(per_frame));
  RecordProperty("max_residual_shared_bhat", testing::PrintToString(shared));
  // Without posedirs the shared b-hat is exact and no per-frame copy is stored.
  const body::BodyModel m0 = reproj_body(false);
  Subject s0(rt, m0, {}, cfg);
  s0.set_fine_queries(rt, vertex_queries(m0));
  const PosedFrames posed0 = pose_frames(rt, s0, fr.poses, fr.trans, fr.F, false, true);
  EXPECT_FALSE(static_cast<bool>(posed0.bhat_fine));
  const unsigned Q0 = static_cast<unsigned>(s0.fine().Q);
  EXPECT_LT(max_reproj_residual(rt, s0.fine(), posed0, fr.F, J, {s0.fine().d_bhat.mem(), 0, Q0}), 1e-5f);
}

// The same through a training Stage: frame store -> Stage::load -> compose -> L_reproj, with a stand-in
// network that predicts the body's own weights and zero residuals. A store without b-hat is refused.
TEST(Reproj, StageLossIsZeroAtBodyWeights) {
  Runtime& rt = test::runtime();
  const body::BodyModel m = reproj_body(true);
  const ModelConfig cfg = reproj_config();
  Subject s(rt, m, {}, cfg);
  s.set_fine_queries(rt, vertex_queries(m));
  const QueryData& q = s.fine();
  const int J = m.num_joints, Q = q.Q, B = 2;
  const ReprojFrames fr(J);
  body::PoseBatch pb;
  pb.frames = fr.F, pb.poses = fr.poses, pb.trans = fr.trans;
  const body::PosedMeshes scans = body::pose_cpu(m, pb);
  std::vector<CaptureFrame> frames(fr.F);
  const size_t V3 = static_cast<size_t>(m.num_vertices) * 3;
  for (int f = 0; f < fr.F; ++f) {
    frames[f].name = "frame_" + std::to_string(f);
    frames[f].scan_points.assign(scans.vertices.begin() + f * V3, scans.vertices.begin() + (f + 1) * V3);
    frames[f].scan_normals.assign(scans.normals.begin() + f * V3, scans.normals.begin() + (f + 1) * V3);
    frames[f].pose.assign(fr.poses.begin() + f * J * 3, fr.poses.begin() + (f + 1) * J * 3);
    frames[f].trans.assign(fr.trans.begin() + f * 3, fr.trans.begin() + (f + 1) * 3);
  }
  // Stand-in network: r = 0, nh = +z, w = the body's weights, network layout [C][ld], j = f*Q + i.
  const size_t ld = static_cast<size_t>(B) * Q;
  std::vector<float> nh(3 * ld, 0.f), w(J * ld);
  std::fill(nh.begin() + 2 * ld, nh.end(), 1.f);
  for (int k = 0; k < J; ++k)
    for (int f = 0; f < B; ++f)
      for (int i = 0; i < Q; ++i) w[k * ld + f * Q + i] = q.w_body[static_cast<size_t>(k) * Q + i];
  Buffer r = Buffer::from(rt, std::vector<float>(3 * ld, 0.f)), nhb = Buffer::from(rt, nh), wb = Buffer::from(rt, w);
  // A fixed network: its outputs are the buffers above, backward does nothing.
  struct FixedOutputs final : StageNetwork {
    nn::PointView r, nh, w;
    void forward(bool) override {}
    void backward(const nn::PointView&, const nn::PointView&, const nn::PointView*) override {}
    nn::PointView coord() const override { return r; }
    nn::PointView normal() const override { return nh; }
    bool predicts_weights() const override { return true; }
    nn::PointView weights() const override { return w; }
  };
  auto net = std::make_unique<FixedOutputs>();
  net->r = {r.mem(), 0, 3, ld, ld};
  net->nh = {nhb.mem(), 0, 3, ld, ld};
  net->w = {wb.mem(), 0, static_cast<size_t>(J), ld, ld};
  StageInputs in;
  in.queries = &q;
  in.frames = B;
  in.base = &q.d_bhat;
  Stage stage(rt, cfg, s, std::move(net), in);
  const FrameStore st = make_frame_store(rt, s, frames, cfg.scan_points, 1, false, true);
  for (const std::vector<int>& idx : {std::vector<int>{2, 0}, std::vector<int>{1, 2}}) {
    stage.load(rt, st, idx);
    stage.forward(rt, true);
    const StepLosses l = stage.losses_and_backward(rt, 0);
    EXPECT_LT(l.terms.at("reproj"), 1e-10);  // mean |e|^2, m^2
  }
  const FrameStore no_bhat = make_frame_store(rt, s, frames, cfg.scan_points, 1, false, false);
  stage.load(rt, no_bhat, {0, 1});
  stage.forward(rt, true);
  test::expect_error([&] { stage.losses_and_backward(rt, 0); }, ErrorCode::kInvalidArgument, {"with_bhat"});
  // The paper's unsquared norm (loss.reproj_power 1) vanishes there too.
  ModelConfig c1 = cfg;
  c1.loss.reproj_power = 1.f;
  auto net1 = std::make_unique<FixedOutputs>();
  net1->r = {r.mem(), 0, 3, ld, ld};
  net1->nh = {nhb.mem(), 0, 3, ld, ld};
  net1->w = {wb.mem(), 0, static_cast<size_t>(J), ld, ld};
  Stage stage1(rt, c1, s, std::move(net1), in);
  stage1.load(rt, st, {2, 0});
  stage1.forward(rt, true);
  EXPECT_LT(stage1.losses_and_backward(rt, 0).terms.at("reproj"), 1e-5);  // mean |e|, m
}

// The stages' inputs per method: the body's weights (POP), the field's (ablation b) or the network's
// (SkiRT); a Stage without its queries, base points or network is refused.
TEST(StageInputs, FixedWeightsFollowTheMethodAndMissingInputsAreRefused) {
  Runtime& rt = test::runtime();
  const body::BodyModel m = reproj_body(false);
  const ModelConfig cfg = reproj_config();
  Subject s(rt, m, {}, cfg);
  s.set_fine_queries(rt, vertex_queries(m));
  const QueryData& q = s.fine();
  const Buffer base = Buffer::from(rt, q.bhat), w_field = Buffer::from(rt, q.w_body);
  const StageInputs pop = fine_stage_inputs(make_config("quick", "pop"), q, 2, base, nullptr);
  EXPECT_EQ(pop.w_fixed, &q.d_w_body);
  EXPECT_EQ(pop.w_target, nullptr);
  EXPECT_EQ(fine_stage_inputs(make_config("quick", "ablation_b"), q, 2, base, &w_field).w_fixed, &w_field);
  const StageInputs skirt = fine_stage_inputs(make_config("quick", "skirt"), q, 2, base, &w_field);
  EXPECT_EQ(skirt.w_fixed, nullptr);
  EXPECT_EQ(skirt.w_target, &w_field);
  EXPECT_EQ(skirt.base, &base);
  EXPECT_FALSE(skirt.is_coarse);
  const StageInputs coarse = coarse_stage_inputs(q, 2);
  EXPECT_TRUE(coarse.is_coarse);
  EXPECT_EQ(coarse.base, &q.d_bhat);
  EXPECT_EQ(coarse.w_fixed, &q.d_w_body);
  test::expect_error([&] { Stage(rt, cfg, s, nullptr, skirt); }, ErrorCode::kInvalidArgument, {"network missing"});
  test::expect_error([&] { Stage(rt, cfg, s, nullptr, StageInputs{}); }, ErrorCode::kInvalidArgument,
                     {"queries, base points or network missing"});
}

// The mechanism field.body_near is for: base points close to the body (a trouser leg) take the body's own
// weights, which never blend the two legs, while base points far from it between the legs (a skirt's hem)
// keep the field's, which do.
TEST(FieldAtBase, BodyNearKeepsTightLegsApartAndLetsAHemBlend) {
  Runtime& rt = test::runtime();
  const body::BodyModel m = reproj_body(false);
  ModelConfig cfg = reproj_config();
  cfg.field.res_xy = 48, cfg.field.res_z = 20;
  cfg.field.body_near = 0.02f;
  ASSERT_TRUE(cfg.needs_coarse());
  Subject s(rt, m, {}, cfg);
  const QueryData& q = s.fine();
  const int J = m.num_joints, Q = q.Q;
  const field::LbsField fld = build_field(rt, m, cfg);
  std::vector<int> side(J);
  for (int j = 0; j < J; ++j) side[j] = leg_side(m.joint_names[j]);
  auto both_legs = [&](const std::vector<float>& w, int i) {
    double l = 0, r = 0;
    for (int j = 0; j < J; ++j) (side[j] > 0 ? l : r) += side[j] ? w[size_t(j) * Q + i] : 0.0;
    return std::min(l, r) >= kLegBlendFloor;
  };
  // Tight: every base point 1 cm out along the body's normal.
  std::vector<float> tight(q.bhat);
  for (size_t k = 0; k < tight.size(); ++k) tight[k] += 0.01f * q.tnrm[k];
  Buffer w;
  query_field(rt, fld, cfg, q, Buffer::from(rt, tight), w);
  const std::vector<float> wt = w.to_vector(rt);
  for (size_t k = 0; k < wt.size(); ++k) ASSERT_NEAR(wt[k], q.w_body[k], 1e-6) << "entry " << k;
  // A hem: the lower-leg queries moved onto the plane between the legs (x = 0), at least 2 d away.
  std::vector<float> hem(q.bhat);
  std::vector<int> moved;
  for (int i = 0; i < Q; ++i) {
    int dom = 0;
    for (int j = 1; j < J; ++j)
      if (q.w_body[size_t(j) * Q + i] > q.w_body[size_t(dom) * Q + i]) dom = j;
    if (region_of_joint(m.joint_names[dom]) != Region::kLowerLegs || std::fabs(q.bhat[i]) < 2 * cfg.field.body_near)
      continue;
    hem[i] = 0.f;
    moved.push_back(i);
  }
  ASSERT_GE(moved.size(), 20u);
  query_field(rt, fld, cfg, q, Buffer::from(rt, hem), w);
  const std::vector<float> wh = w.to_vector(rt);
  ModelConfig plain = cfg;
  plain.field.body_near = 0.f;
  query_field(rt, fld, plain, q, Buffer::from(rt, hem), w);
  const std::vector<float> wf = w.to_vector(rt);
  int blended = 0, body_blended = 0;
  for (int i : moved) {
    for (int j = 0; j < J; ++j) ASSERT_EQ(wh[size_t(j) * Q + i], wf[size_t(j) * Q + i]) << "the field's at the hem";
    blended += both_legs(wh, i);
    body_blended += both_legs(q.w_body, i);
  }
  EXPECT_EQ(body_blended, 0);
  EXPECT_GT(blended, static_cast<int>(moved.size()) / 2) << blended << " of " << moved.size();
  for (int i = 0; i < Q; ++i) EXPECT_FALSE(both_legs(wt, i)) << "a tight point moves with both legs: " << i;
}
