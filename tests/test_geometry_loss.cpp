// test_geometry_loss.cpp: device loss terms, gradients, point-adaptive weights and metrics against
// the double-precision CPU references (loss_reference.hpp), gradients against central finite
// differences of the full device pipeline (grid matching + loss), and analytic metric cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "base/error.hpp"
#include "geometry/adaptive_weights.hpp"
#include "geometry/loss_reference.hpp"
#include "geometry/losses.hpp"
#include "geometry/metrics.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/nn_reference.hpp"
#include "geometry/point_batch.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

namespace skirt::geometry {
namespace {

using Frames = std::vector<std::vector<float>>;

Frames random_frames(const std::vector<int>& counts, int channels, uint32_t seed, float lo = -1.f, float hi = 1.f) {
  Frames f;
  for (size_t i = 0; i < counts.size(); ++i) f.push_back(test::random_floats(counts[i] * channels, seed + i, lo, hi));
  return f;
}

Frames unit_normals(const std::vector<int>& counts, uint32_t seed) {
  Frames f = random_frames(counts, 3, seed);
  for (auto& v : f)
    for (size_t i = 0; i < v.size(); i += 3) {
      const float l = std::sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]) + 1e-6f;
      for (int c = 0; c < 3; ++c) v[i + c] /= l;
    }
  return f;
}

// Per-point [frames][pad] arrays on device from host frames.
Buffer upload_index(Runtime& rt, const PointBatch& b, const HostIndex& idx) {
  std::vector<int> v(static_cast<size_t>(b.frames) * b.pad, 0);
  for (int f = 0; f < b.frames; ++f) std::copy(idx[f].begin(), idx[f].end(), v.begin() + f * b.pad);
  Buffer out(rt, v.size() * sizeof(int));
  out.write(rt, v.data(), v.size() * sizeof(int));
  return out;
}
Buffer upload_scalars(Runtime& rt, const PointBatch& b, const Frames& w) {
  std::vector<float> v(static_cast<size_t>(b.frames) * b.pad, 0.f);
  for (int f = 0; f < b.frames; ++f) std::copy(w[f].begin(), w[f].end(), v.begin() + f * b.pad);
  return Buffer::from(rt, v);
}
Frames download_scalars(Runtime& rt, const PointBatch& b, const Buffer& buf) {
  const std::vector<float> v = buf.to_vector(rt);
  Frames out(b.frames);
  for (int f = 0; f < b.frames; ++f) out[f].assign(v.begin() + f * b.pad, v.begin() + f * b.pad + b.counts[f]);
  return out;
}
Buffer zeros(Runtime& rt, const PointBatch& b, int channels) {
  Buffer g(rt, b.field_floats(channels) * sizeof(float));
  g.fill(rt, 0.f);
  return g;
}

void expect_term(double got, const RefTerm& ref, double rel, const char* what) {
  EXPECT_NEAR(got, ref.value, rel * std::fabs(ref.value) + 1e-12) << what;
}

void expect_grad(const Frames& got, const RefTerm& ref, double rel, const char* what) {
  double gmax = 0;
  for (const auto& f : ref.grad)
    for (double v : f) gmax = std::max(gmax, std::fabs(v));
  int bad = 0;
  for (size_t f = 0; f < got.size(); ++f)
    for (size_t i = 0; i < got[f].size(); ++i)
      if (std::fabs(got[f][i] - ref.grad[f][i]) > rel * gmax + 1e-12 && bad++ < 5)
        ADD_FAILURE() << what << ": frame " << f << " element " << i << " got " << got[f][i] << " expected "
                      << ref.grad[f][i];
  EXPECT_EQ(bad, 0) << what;
}

struct Scene {
  std::vector<int> pc = {300, 257}, sc = {280, 310};
  Frames pred, pred_n, scan, scan_n, pw, sw;
  HostIndex p2s, s2p;
  Scene() {
    pred = random_frames(pc, 3, 10);
    pred_n = unit_normals(pc, 20);
    scan = random_frames(sc, 3, 30);
    scan_n = unit_normals(sc, 40);
    pw = random_frames(pc, 1, 50, 0.f, 1.f);
    sw = random_frames(sc, 1, 60, 0.f, 1.f);
    p2s = nearest_ref(scan, pred);
    s2p = nearest_ref(pred, scan);
  }
};

// Every term on device against the CPU reference: value, per-frame means, gradient; both layouts,
// both reductions, with and without per-point weights.
TEST(GeometryLoss, TermsMatchCpuReference) {
  Runtime& rt = test::runtime();
  const Scene s;
  LossWorkspace ws(rt, 8);
  for (BatchLayout layout : {BatchLayout::kFrameMajor, BatchLayout::kChannelMajor})
    for (Reduction red : {Reduction::kMeanOverPoints, Reduction::kMeanOfFrameMeans})
      for (bool weighted : {false, true}) {
        SCOPED_TRACE(::testing::Message() << "layout " << static_cast<int>(layout) << " reduction "
                                          << static_cast<int>(red) << " weighted " << weighted);
        // Channel-major batches also get paddings that are not multiples of the work-group size.
        const bool odd = layout == BatchLayout::kChannelMajor;
        const PointBatch pred = PointBatch::upload(rt, s.pred, layout, odd ? 308 : 0);
        const PointBatch scan = PointBatch::upload(rt, s.scan, layout, odd ? 324 : 0);
        const Buffer pn = upload_field(rt, pred, s.pred_n, 3), sn = upload_field(rt, scan, s.scan_n, 3);
        const Buffer p2s = upload_index(rt, pred, s.p2s), s2p = upload_index(rt, scan, s.s2p);
        const Buffer pw = upload_scalars(rt, pred, s.pw), sw = upload_scalars(rt, scan, s.sw);
        const Frames* hpw = weighted ? &s.pw : nullptr;
        const Frames* hsw = weighted ? &s.sw : nullptr;
        Buffer per_frame(rt, 2 * sizeof(float));

        Buffer g = zeros(rt, pred, 3);
        loss_s2m(rt, ws, TermOut{0, red, &per_frame}, scan, pred, s2p, weighted ? &sw : nullptr, Grad{&g, 1.f});
        RefTerm ref = s2m_ref(s.scan, s.pred, s.s2p, hsw, red);
        expect_term(ws.read(rt)[0], ref, 2e-5, "s2m");
        const std::vector<float> pf = per_frame.to_vector(rt);
        for (int f = 0; f < 2; ++f) EXPECT_NEAR(pf[f], ref.per_frame[f], 2e-5 * ref.per_frame[f]) << "s2m frame";
        expect_grad(download_field(rt, pred, g, 3), ref, 1e-5, "s2m grad");

        g = zeros(rt, pred, 3);
        loss_m2s_plane(rt, ws, TermOut{1, red}, pred, scan, sn, p2s, weighted ? &pw : nullptr, Grad{&g, 1.f});
        ref = m2s_plane_ref(s.pred, s.scan, s.scan_n, s.p2s, hpw, red);
        expect_term(ws.read(rt)[1], ref, 2e-5, "m2s");
        expect_grad(download_field(rt, pred, g, 3), ref, 1e-5, "m2s grad");

        g = zeros(rt, pred, 3);
        loss_normal_l1(rt, ws, TermOut{2, red}, pred, pn, scan, sn, p2s, weighted ? &pw : nullptr, Grad{&g, 1.f});
        ref = normal_l1_ref(s.pred_n, s.scan_n, s.p2s, hpw, red);
        expect_term(ws.read(rt)[2], ref, 2e-5, "normal l1");
        expect_grad(download_field(rt, pred, g, 3), ref, 1e-5, "normal l1 grad");

        for (bool per_component : {true, false}) {
          g = zeros(rt, pred, 3);
          loss_mean_square(rt, ws, TermOut{3, red}, pred, pred.xyz, 3, per_component, weighted ? &pw : nullptr,
                           Grad{&g, 1.f});
          ref = mean_square_ref(s.pred, 3, per_component, hpw, red);
          expect_term(ws.read(rt)[3], ref, 2e-5, "mean square");
          expect_grad(download_field(rt, pred, g, 3), ref, 1e-5, "mean square grad");
        }

        for (float pw_exp : {1.f, 1.5f}) {
          g = zeros(rt, pred, 3);
          loss_mean_norm_pow(rt, ws, TermOut{3, red}, pred, pred.xyz, 3, pw_exp, weighted ? &pw : nullptr,
                             Grad{&g, 1.f});
          ref = mean_norm_pow_ref(s.pred, 3, pw_exp, hpw, red);
          expect_term(ws.read(rt)[3], ref, 2e-5, "mean norm pow");
          expect_grad(download_field(rt, pred, g, 3), ref, 1e-5, "mean norm pow grad");
        }

        // L_LBS on J = 22 channels.
        const Frames wa = random_frames(s.pc, 22, 70, 0.f, 1.f), wb = random_frames(s.pc, 22, 80, 0.f, 1.f);
        const Buffer a = upload_field(rt, pred, wa, 22), b = upload_field(rt, pred, wb, 22);
        g = zeros(rt, pred, 22);
        loss_mean_abs(rt, ws, TermOut{4, red}, pred, a, b, 22, weighted ? &pw : nullptr, Grad{&g, 1.f});
        ref = mean_abs_ref(wa, wb, 22, hpw, red);
        expect_term(ws.read(rt)[4], ref, 2e-5, "mean abs");
        expect_grad(download_field(rt, pred, g, 22), ref, 1e-5, "mean abs grad");
      }
}

TEST(GeometryLoss, LatentL2AndGradientAccumulation) {
  Runtime& rt = test::runtime();
  LossWorkspace ws(rt, 4);
  const std::vector<float> z = test::random_floats(1000, 90, -0.1f, 0.1f);
  const Buffer zb = Buffer::from(rt, z);
  Buffer g = Buffer::from(rt, std::vector<float>(1000, 1.f));
  loss_latent_l2(rt, ws, 2, zb, z.size(), Grad{&g, 3.f});
  const RefTerm ref = latent_l2_ref(z);
  EXPECT_NEAR(ws.read(rt)[2], ref.value, 1e-5 * ref.value);
  const std::vector<float> got = g.to_vector(rt);
  for (size_t i = 0; i < z.size(); ++i) ASSERT_NEAR(got[i], 1.f + 3.f * ref.grad[0][i], 1e-6) << i;
}

// Well-separated predictions on a 5 x 5 x 2 lattice (spacing 0.2, jitter 0.01) with two scan points per
// site, so no
// nearest-neighbour switch happens within the finite-difference step.
struct FdScene {
  Frames pred, pred_n, scan, scan_n;
  FdScene() {
    std::mt19937 g(5);
    std::uniform_real_distribution<float> jit(-0.01f, 0.01f);
    for (int f = 0; f < 2; ++f) {
      std::vector<float> p, pn, s, sn;
      for (int a = 0; a < 5; ++a)
        for (int b = 0; b < 5; ++b)
          for (int c = 0; c < 2; ++c) {
            const float x = 0.2f * a + f * 0.05f, y = 0.2f * b, z = 0.2f * c;
            p.insert(p.end(), {x + jit(g), y + jit(g), z + jit(g)});
            // One scan point close to the site, one at a fixed offset: every match has a wide margin.
            s.insert(s.end(), {x + jit(g), y + jit(g), z + jit(g)});
            s.insert(s.end(), {x + 0.06f + jit(g), y + jit(g), z + 0.04f + jit(g)});
          }
      pred.push_back(p);
      scan.push_back(s);
    }
    pred_n = unit_normals({50, 50}, 7);
    scan_n = unit_normals({100, 100}, 8);
  }
};

// Central differences of the full device pipeline (grid matching + term) against the device gradient.
void check_fd(const char* what, const Frames& x0, int channels,
              const std::function<float(Runtime&, const Frames&, Buffer* grad)>& eval, const PointBatch& layout) {
  Runtime& rt = test::runtime();
  Buffer g = zeros(rt, layout, channels);
  eval(rt, x0, &g);
  const Frames grad = download_field(rt, layout, g, channels);
  const float h = 1e-3f;
  double gmax = 0;
  for (const auto& f : grad)
    for (float v : f) gmax = std::max(gmax, static_cast<double>(std::fabs(v)));
  ASSERT_GT(gmax, 0) << what;
  int bad = 0;
  for (size_t f = 0; f < x0.size(); ++f)
    for (size_t i = 0; i < x0[f].size(); ++i) {
      Frames xp = x0, xm = x0;
      xp[f][i] += h;
      xm[f][i] -= h;
      const double fd = (static_cast<double>(eval(rt, xp, nullptr)) - eval(rt, xm, nullptr)) / (2.0 * h);
      // fp32 loss values: allow 1 % of the largest gradient entry plus 2 % of this one.
      if (std::fabs(fd - grad[f][i]) > 1e-2 * gmax + 2e-2 * std::fabs(fd) && bad++ < 5)
        ADD_FAILURE() << what << ": frame " << f << " element " << i << " fd " << fd << " analytic " << grad[f][i];
    }
  EXPECT_EQ(bad, 0) << what;
}

TEST(GeometryLoss, GradientsMatchFiniteDifferences) {
  Runtime& rt = test::runtime();
  const FdScene s;
  LossWorkspace ws(rt, 4);
  const PointBatch scan = PointBatch::upload(rt, s.scan);
  const Buffer sn = upload_field(rt, scan, s.scan_n, 3);
  const PointBatch layout = PointBatch::upload(rt, s.pred);
  const Buffer w = upload_scalars(rt, layout, random_frames({50, 50}, 1, 9, 0.2f, 1.f));
  PointGrid scan_grid;
  scan_grid.build(rt, scan);
  for (Reduction red : {Reduction::kMeanOverPoints, Reduction::kMeanOfFrameMeans}) {
    SCOPED_TRACE(static_cast<int>(red));
    // s2m and m2s with matching recomputed on device at every evaluation.
    check_fd(
        "s2m", s.pred, 3,
        [&](Runtime& r, const Frames& x, Buffer* g) {
          const PointBatch pred = PointBatch::upload(r, x);
          PointGrid pg;
          pg.build(r, pred);
          Buffer idx, d2;
          pg.nearest(r, scan, idx, d2);
          loss_s2m(r, ws, TermOut{0, red}, scan, pred, idx, nullptr, Grad{g, 1.f});
          return ws.read(r)[0];
        },
        layout);
    check_fd(
        "m2s weighted", s.pred, 3,
        [&](Runtime& r, const Frames& x, Buffer* g) {
          const PointBatch pred = PointBatch::upload(r, x);
          Buffer idx, d2;
          scan_grid.nearest(r, pred, idx, d2);
          loss_m2s_plane(r, ws, TermOut{1, red}, pred, scan, sn, idx, &w, Grad{g, 1.f});
          return ws.read(r)[1];
        },
        layout);
    Buffer p2s, d2;
    scan_grid.nearest(rt, layout, p2s, d2);
    // Keep every |n_pred - n_q| component away from the kink at 0 (farther than the step).
    Frames pn0 = s.pred_n;
    const std::vector<int> match = [&] {
      std::vector<int> v(2 * layout.pad);
      p2s.read(rt, v.data(), v.size() * sizeof(int));
      return v;
    }();
    for (int f = 0; f < 2; ++f)
      for (int i = 0; i < 50; ++i)
        for (int c = 0; c < 3; ++c) {
          float& v = pn0[f][3 * i + c];
          const float e = v - s.scan_n[f][3 * match[f * layout.pad + i] + c];
          if (std::fabs(e) < 0.02f) v += e >= 0.f ? 0.03f : -0.03f;
        }
    check_fd(
        "normal l1", pn0, 3,
        [&](Runtime& r, const Frames& x, Buffer* g) {
          const Buffer pn = upload_field(r, layout, x, 3);
          loss_normal_l1(r, ws, TermOut{2, red}, layout, pn, scan, sn, p2s, &w, Grad{g, 1.f});
          return ws.read(r)[2];
        },
        layout);
    for (bool per_component : {true, false})
      check_fd(
          "mean square", s.pred, 3,
          [&](Runtime& r, const Frames& x, Buffer* g) {
            const Buffer xb = upload_field(r, layout, x, 3);
            loss_mean_square(r, ws, TermOut{3, red}, layout, xb, 3, per_component, &w, Grad{g, 1.f});
            return ws.read(r)[3];
          },
          layout);
    check_fd(
        "mean norm", s.pred, 3,
        [&](Runtime& r, const Frames& x, Buffer* g) {
          const Buffer xb = upload_field(r, layout, x, 3);
          loss_mean_norm_pow(r, ws, TermOut{3, red}, layout, xb, 3, 1.f, &w, Grad{g, 1.f});
          return ws.read(r)[3];
        },
        layout);
    // a = ref +- (0.05..0.5): away from the kink of |a - ref|.
    const Frames ref = random_frames({50, 50}, 4, 11, 0.f, 1.f);
    Frames a0 = random_frames({50, 50}, 4, 12, -0.5f, 0.5f);
    for (int f = 0; f < 2; ++f)
      for (size_t i = 0; i < a0[f].size(); ++i) a0[f][i] = ref[f][i] + (a0[f][i] >= 0.f ? 0.05f : -0.05f) + a0[f][i];
    const Buffer rb = upload_field(rt, layout, ref, 4);
    check_fd(
        "mean abs", a0, 4,
        [&](Runtime& r, const Frames& x, Buffer* g) {
          const Buffer ab = upload_field(r, layout, x, 4);
          loss_mean_abs(r, ws, TermOut{0, red}, layout, ab, rb, 4, nullptr, Grad{g, 1.f});
          return ws.read(r)[0];
        },
        layout);
  }
  // Latent L2 (flat): central differences on a few entries.
  std::vector<float> z = test::random_floats(64, 13, -0.5f, 0.5f);
  Buffer g = Buffer::from(rt, std::vector<float>(64, 0.f));
  loss_latent_l2(rt, ws, 0, Buffer::from(rt, z), 64, Grad{&g, 1.f});
  const std::vector<float> gz = g.to_vector(rt);
  for (int i = 0; i < 64; i += 7) {
    std::vector<float> zp = z, zm = z;
    zp[i] += 1e-3f;
    zm[i] -= 1e-3f;
    loss_latent_l2(rt, ws, 0, Buffer::from(rt, zp), 64, Grad{});
    const double lp = ws.read(rt)[0];
    loss_latent_l2(rt, ws, 0, Buffer::from(rt, zm), 64, Grad{});
    const double lm = ws.read(rt)[0];
    EXPECT_NEAR((lp - lm) / 2e-3, gz[i], 1e-2 * std::fabs(gz[i]) + 1e-4) << i;
  }
}

TEST(GeometryLoss, AdaptiveWeightsMatchCpu) {
  Runtime& rt = test::runtime();
  Frames pts = random_frames({600, 450}, 3, 100);
  for (int i = 0; i < 20; ++i) pts[1][3 * i] += 3.f;  // sparse outliers get large radii
  const PointBatch pred = PointBatch::upload(rt, pts);
  LossWorkspace ws(rt, 4);
  PointGrid grid;
  Buffer radius, weights, frame_stats;
  for (AdaptiveMode mode : {AdaptiveMode::kBinary, AdaptiveMode::kSmooth}) {
    point_adaptive_weights(rt, ws, grid, pred, mode, radius, weights, frame_stats, 1, 2);
    const Frames r = download_scalars(rt, pred, radius);
    for (int f = 0; f < 2; ++f) {
      const std::vector<float> rr = knn_radius_cpu(pts[f], 5);
      for (size_t i = 0; i < rr.size(); ++i) ASSERT_NEAR(r[f][i], rr[i], 1e-5f * rr[i] + 1e-7f);
    }
    const Frames got = download_scalars(rt, pred, weights);
    const Frames ref = adaptive_weights_ref(r, mode == AdaptiveMode::kBinary);
    const std::vector<float> stats = ws.read(rt);
    double mean = 0, n = 0;
    for (const auto& f : r)
      for (float d : f) mean += d, n += 1;
    mean /= n;
    EXPECT_NEAR(stats[1], mean, 1e-5 * mean);
    int zeros_seen = 0;
    for (int f = 0; f < 2; ++f)
      for (size_t i = 0; i < ref[f].size(); ++i) {
        ASSERT_NEAR(got[f][i], ref[f][i], 1e-4f * ref[f][i] + 1e-6f) << "frame " << f << " point " << i;
        zeros_seen += got[f][i] == 0.f;
      }
    if (mode == AdaptiveMode::kBinary) EXPECT_GT(zeros_seen, 0);  // the outliers are cut
  }
}

// The reference (get_adaptive_point_loss_weights, use_thres): points below the whole batch's mean + std
// get weight 1 in both modes; above it smooth gives 2^(-z/2) with z normalised over the point's own
// frame. Two frames of different spread make per-frame and batch statistics disagree.
TEST(GeometryLoss, AdaptiveSmoothWeightsThresholdOnBatchAndNormalisePerFrame) {
  Runtime& rt = test::runtime();
  Frames r(2);  // frame 0: dense with sparse points far out; frame 1: narrower, shifted, a short tail
  for (float u : test::random_floats(300, 71, 0.f, 1.f)) r[0].push_back(0.01f + 0.01f * u);
  for (int i = 0; i < 12; ++i) r[0].push_back(0.08f + 0.02f * i);
  for (float u : test::random_floats(200, 72, 0.f, 1.f)) r[1].push_back(0.05f + 0.02f * u);
  for (int i = 0; i < 10; ++i) r[1].push_back(0.09f + 0.005f * i);
  const PointBatch layout = PointBatch::allocate(rt, {static_cast<int>(r[0].size()), static_cast<int>(r[1].size())});
  const Buffer radius = upload_scalars(rt, layout, r);
  LossWorkspace ws(rt, 4);
  Buffer weights, frame_stats;
  // Plain statistics: [0] the batch, [1 + f] frame f (mean, unbiased std).
  std::vector<std::pair<double, double>> st;
  for (int g = -1; g < 2; ++g) {
    double s = 0, ss = 0, n = 0;
    for (int f = 0; f < 2; ++f)
      if (g < 0 || g == f)
        for (float d : r[f]) s += d, n += 1;
    const double m = s / n;
    for (int f = 0; f < 2; ++f)
      if (g < 0 || g == f)
        for (float d : r[f]) ss += (d - m) * (d - m);
    st.push_back({m, std::sqrt(ss / (n - 1))});
  }
  const double thr = st[0].first + st[0].second;
  for (AdaptiveMode mode : {AdaptiveMode::kBinary, AdaptiveMode::kSmooth}) {
    const bool binary = mode == AdaptiveMode::kBinary;
    adaptive_weights_from_radii(rt, ws, layout, radius, mode, weights, frame_stats, 1, 2);
    const Frames got = download_scalars(rt, layout, weights), ref = adaptive_weights_ref(r, binary);
    int below = 0, above = 0, batch_z_differs = 0;
    for (int f = 0; f < 2; ++f)
      for (size_t i = 0; i < r[f].size(); ++i) {
        const double d = r[f][i];
        ASSERT_NEAR(got[f][i], ref[f][i], 1e-4f * ref[f][i] + 1e-6f) << "frame " << f << " point " << i;
        ASSERT_GT(std::fabs(d - thr), 1e-6) << "a radius on the threshold: pick other values";
        if (d < thr) {
          ASSERT_EQ(got[f][i], 1.f) << "frame " << f << " point " << i;
          ++below;
          continue;
        }
        ++above;
        const double z = std::fmin((d - st[1 + f].first) / st[1 + f].second, 20.0);
        const double zb = std::fmin((d - st[0].first) / st[0].second, 20.0);
        ASSERT_NEAR(got[f][i], binary ? 0.0 : std::exp2(-0.5 * z), 1e-5) << "frame " << f << " point " << i;
        batch_z_differs += std::fabs(std::exp2(-0.5 * z) - std::exp2(-0.5 * zb)) > 0.05;
      }
    EXPECT_GT(below, 300);
    EXPECT_GT(above, 15);
    if (!binary) EXPECT_GT(batch_z_differs, 8);  // batch statistics would give other smooth weights
  }
}

TEST(GeometryMetrics, SelfIsZeroAndPlaneOffsetIsAnalytic) {
  Runtime& rt = test::runtime();
  // A plane z = 0 sampled on a 40 x 40 lattice, normals +z; predictions: the same lattice at z = d.
  const float d = 0.01f;
  std::vector<float> plane, shifted, nz, tilted;
  for (int a = 0; a < 40; ++a)
    for (int b = 0; b < 40; ++b) {
      plane.insert(plane.end(), {0.01f * a, 0.01f * b, 0.f});
      shifted.insert(shifted.end(), {0.01f * a, 0.01f * b, d});
      nz.insert(nz.end(), {0.f, 0.f, 1.f});
      tilted.insert(tilted.end(), {0.6f, 0.f, 0.8f});
    }
  const PointBatch scan = PointBatch::upload(rt, {plane, plane});
  const Buffer sn = upload_field(rt, scan, {nz, nz}, 3);
  Metrics self = evaluate_metrics(rt, scan, sn, scan, sn);
  EXPECT_EQ(self.cd, 0.0);
  EXPECT_EQ(self.nml, 0.0);
  const PointBatch pred = PointBatch::upload(rt, {shifted, plane});
  const Buffer pn = upload_field(rt, pred, {tilted, nz}, 3);
  const Metrics m = evaluate_metrics(rt, pred, pn, scan, sn);
  // Frame 0: s2m = m2s = d^2, NML = (0.6 + 0 + 0.2) / 3; frame 1: all zero.
  EXPECT_NEAR(m.cd_frames[0], 2.0 * d * d, 1e-9);
  EXPECT_NEAR(m.nml_frames[0], 0.8 / 3, 1e-6);
  EXPECT_NEAR(m.cd_frames[1], 0.0, 1e-12);
  EXPECT_NEAR(m.cd, d * d, 1e-9);
  EXPECT_NEAR(m.cd_e4(), 1e4 * d * d, 1e-5);
  EXPECT_NEAR(m.nml_e1(), 10 * 0.4 / 3, 1e-5);
}

TEST(GeometryMetrics, RandomSetsMatchCpu) {
  Runtime& rt = test::runtime();
  const Scene s;
  const PointBatch pred = PointBatch::upload(rt, s.pred), scan = PointBatch::upload(rt, s.scan);
  const Metrics m =
      evaluate_metrics(rt, pred, upload_field(rt, pred, s.pred_n, 3), scan, upload_field(rt, scan, s.scan_n, 3));
  const MetricsRef r = metrics_ref(s.pred, s.pred_n, s.scan, s.scan_n);
  EXPECT_NEAR(m.cd, r.cd, 2e-5 * r.cd);
  EXPECT_NEAR(m.nml, r.nml, 2e-5 * r.nml);
  for (int f = 0; f < 2; ++f) {
    EXPECT_NEAR(m.cd_frames[f], r.cd_frames[f], 2e-5 * r.cd_frames[f]);
    EXPECT_NEAR(m.nml_frames[f], r.nml_frames[f], 2e-5 * r.nml_frames[f]);
  }
}

TEST(GeometryLoss, BadInputsAreErrors) {
  Runtime& rt = test::runtime();
  const Scene s;
  LossWorkspace ws(rt, 2);
  const PointBatch pred = PointBatch::upload(rt, s.pred), scan = PointBatch::upload(rt, s.scan);
  const PointBatch one = PointBatch::upload(rt, {s.pred[0]});
  const Buffer s2p = upload_index(rt, scan, s.s2p);
  auto code_of = [](auto&& fn) {
    try {
      fn();
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kOk;
  };
  EXPECT_EQ(code_of([&] { loss_s2m(rt, ws, TermOut{5}, scan, pred, s2p, nullptr, Grad{}); }),
            ErrorCode::kInvalidArgument);
  EXPECT_EQ(code_of([&] { loss_s2m(rt, ws, TermOut{0}, scan, one, s2p, nullptr, Grad{}); }), ErrorCode::kInvalidSize);
  Buffer small(rt, 16);
  EXPECT_EQ(code_of([&] { loss_s2m(rt, ws, TermOut{0}, scan, pred, small, nullptr, Grad{}); }),
            ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { loss_mean_square(rt, ws, TermOut{0}, pred, small, 3, true, nullptr, Grad{}); }),
            ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { loss_latent_l2(rt, ws, 0, small, 100, Grad{}); }), ErrorCode::kInvalidSize);
}

}  // namespace
}  // namespace skirt::geometry
