// test_field_smoother.cpp: the Laplacian smoother. The device passes and energy against plain dense
// C++; the whole coarse-to-fine schedule against its host twin; and, on the reference grid, simplex
// rows everywhere, pinned voxels unchanged, the paper's energy falling by a stated factor, and the
// reason the field exists: a smooth blend between the legs where the nearest-surface field jumps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "base/error.hpp"
#include "body/procedural_body.hpp"
#include "field/diffusion.hpp"
#include "field/field_query.hpp"
#include "field/smoother.hpp"
#include "field/smoother_device.hpp"
#include "runtime/runtime.hpp"
#include "test_field_support.hpp"
#include "test_support.hpp"

namespace skirt::field {
namespace {

GridSpec small_grid() {
  GridSpec g;
  g.lo = {-0.4f, -1.f, -0.3f};
  g.hi = {0.4f, 0.3f, 0.3f};
  g.n = {21, 34, 11};  // odd sizes: partial work-groups and tails
  return g;
}

// A random field with rows on the simplex and a random pinned pattern.
void random_level(const GridSpec& g, int J, std::vector<float>& w, std::vector<float>& anchor,
                  std::vector<float>& keep) {
  const size_t nvox = g.voxels();
  w = test::random_floats(nvox * J, 21, 0.f, 1.f);
  project_host(g, J, w);
  const std::vector<float> r = test::random_floats(nvox, 22, 0.f, 1.f);
  keep.resize(nvox);
  anchor.resize(nvox * J);
  for (size_t v = 0; v < nvox; ++v) {
    const float beta = r[v] < 0.3f ? 1.f : (r[v] < 0.4f ? 0.5f : 0.f);
    keep[v] = 1.f - beta;
    for (int j = 0; j < J; ++j) anchor[j * nvox + v] = beta * w[j * nvox + v];
  }
}

TEST(FieldSmoother, DevicePassesMatchDenseHostLoops) {
  Runtime& rt = test::runtime();
  const GridSpec g = small_grid();
  const int J = 3;
  std::vector<float> w, anchor, keep;
  random_level(g, J, w, anchor, keep);
  DeviceRelaxer dev(rt, J);
  dev.begin(g, anchor, keep, w);
  EXPECT_NEAR(dev.energy(), laplacian_energy_host(g, J, w), 1e-5);
  std::vector<float> host = w, tmp;
  for (int p = 0; p < 6; ++p) {
    const float dh = relax_pass_host(g, J, host, anchor, keep, tmp);
    host.swap(tmp);
    const float dd = dev.pass();
    EXPECT_NEAR(dd, dh, 1e-5f) << "pass " << p;
  }
  dev.project();
  project_host(g, J, host);
  const std::vector<float> d = dev.result();
  ASSERT_EQ(d.size(), host.size());
  for (size_t i = 0; i < d.size(); ++i) ASSERT_NEAR(d[i], host[i], 1e-5f) << i;
  EXPECT_NEAR(dev.energy(), laplacian_energy_host(g, J, host), 1e-5);
}

// update() (mode 2 of skirt_field_relax_z, the Poisson multigrid's residual) is one host pass minus the
// field, and leaves the field as it was; an empty start is a zero field.
TEST(FieldSmoother, DeviceUpdateIsOnePassMinusTheField) {
  Runtime& rt = test::runtime();
  const GridSpec g = small_grid();
  const int J = 3;
  std::vector<float> w, anchor, keep, next;
  random_level(g, J, w, anchor, keep);
  DeviceRelaxer dev(rt, J);
  dev.begin(g, anchor, keep, w);
  relax_pass_host(g, J, w, anchor, keep, next);
  const std::vector<float> upd = unpad_rows(dev.update().to_vector(rt), g.n[0]);
  ASSERT_EQ(upd.size(), w.size());
  double big = 0.0;
  for (size_t i = 0; i < w.size(); ++i) {
    ASSERT_NEAR(upd[i], next[i] - w[i], 1e-5f) << i;
    big = std::max(big, double(std::fabs(upd[i])));
  }
  EXPECT_GT(big, 0.05);  // the pass does change the random field
  const std::vector<float> after = dev.result();
  for (size_t i = 0; i < w.size(); ++i) ASSERT_EQ(after[i], w[i]) << i;
  DeviceRelaxer zero(rt, 1);
  zero.begin(g, {}, {}, {});
  for (float x : zero.result()) ASSERT_EQ(x, 0.f);
}

TEST(FieldSmoother, ScheduleMatchesHostTwin) {
  Runtime& rt = test::runtime();
  const body::BodyModel body = test::two_leg_body();
  const DiffusedField nn = diffuse_weights(body, small_grid());
  SmootherConfig cfg;
  cfg.levels = 2;
  cfg.tolerance = 0.f;  // a fixed number of passes, so both backends run the same schedule
  cfg.max_passes = 40;
  cfg.energy_every = 10;
  SmootherReport rd, rh;
  const std::vector<float> d = smooth_field(rt, nn, cfg, &rd);
  const std::vector<float> h = smooth_field_host(nn, cfg, &rh);
  ASSERT_EQ(d.size(), h.size());
  float worst = 0.f;
  for (size_t i = 0; i < d.size(); ++i) worst = std::max(worst, std::fabs(d[i] - h[i]));
  EXPECT_LT(worst, 1e-4f);
  ASSERT_EQ(rd.levels.size(), 2u);
  ASSERT_EQ(rd.levels.back().energy.size(), rh.levels.back().energy.size());
  for (size_t k = 0; k < rd.levels.back().energy.size(); ++k)
    EXPECT_NEAR(rd.levels.back().energy[k].second, rh.levels.back().energy[k].second, 1e-5);
  EXPECT_NEAR(rd.energy_before, rh.energy_before, 1e-5);
}

TEST(FieldSmoother, RejectsBadConfigs) {
  Runtime& rt = test::runtime();
  const DiffusedField nn = diffuse_weights(test::two_leg_body(), small_grid());
  SmootherConfig c;
  c.fidelity = 1.f;
  EXPECT_THROW(smooth_field(rt, nn, c), Error);
  c = {};
  c.levels = 0;
  EXPECT_THROW(smooth_field(rt, nn, c), Error);
  c = {};
  c.anchor_distance = -1.f;
  EXPECT_THROW(smooth_field(rt, nn, c), Error);
}

// The two-leg body on the reference grid, smoothed once for the tests below.
struct Smoothed {
  DiffusedField nn;
  std::vector<float> w;
  SmootherReport report;
};
const Smoothed& two_legs_reference_grid() {
  static const Smoothed s = [] {
    Smoothed r;
    r.nn = diffuse_weights(test::two_leg_body(), GridSpec{});
    r.w = smooth_field(test::runtime(), r.nn, SmootherConfig{}, &r.report);
    return r;
  }();
  return s;
}

TEST(FieldSmoother, RowsStayOnTheSimplexAndPinnedVoxelsKeepTheirWeights) {
  const Smoothed& s = two_legs_reference_grid();
  const GridSpec& g = s.nn.grid;
  const size_t nvox = g.voxels();
  const int J = s.nn.num_joints;
  double worst_sum = 0.0;
  float worst_pin = 0.f;
  size_t pinned = 0;
  for (size_t v = 0; v < nvox; ++v) {
    double sum = 0.0;
    for (int j = 0; j < J; ++j) {
      ASSERT_GE(s.w[j * nvox + v], 0.f);
      sum += s.w[j * nvox + v];
      if (s.nn.inside[v]) worst_pin = std::max(worst_pin, std::fabs(s.w[j * nvox + v] - s.nn.weights[j * nvox + v]));
    }
    pinned += s.nn.inside[v];
    worst_sum = std::max(worst_sum, std::fabs(sum - 1.0));
  }
  EXPECT_LT(worst_sum, 1e-5);
  EXPECT_GT(pinned, 1000u);  // the legs and pelvis hold thousands of voxels
  EXPECT_LT(worst_pin, 1e-5f);
}

TEST(FieldSmoother, PaperEnergyFallsThreefold) {
  const Smoothed& s = two_legs_reference_grid();
  const GridSpec& g = s.nn.grid;
  Runtime& rt = test::runtime();
  const double before = laplacian_energy_device(rt, g, s.nn.num_joints, s.nn.weights);
  const double after = laplacian_energy_device(rt, g, s.nn.num_joints, s.w);
  EXPECT_NEAR(before, s.report.energy_before, 1e-6);
  EXPECT_NEAR(after, s.report.energy_after, 1e-6);
  // With fidelity 0.1 the field keeps W_nn where it is smooth, so the fall comes from its jumps alone.
  EXPECT_LT(after, before / 3.0) << "before " << before << " after " << after;
  const SmootherLevel& fine = s.report.levels.back();
  EXPECT_LT(fine.last_change, SmootherConfig{}.tolerance);  // stopped on the tolerance, not the cap
  EXPECT_LT(fine.passes, SmootherConfig{}.max_passes);
}

// Left-hip weight along the voxel row from the left thigh's centre (x = +0.1) to the right one's
// (x = -0.1) at y = -0.35 (below the pelvis blend), z = 0.
TEST(FieldSmoother, BlendsSmoothlyBetweenTheLegs) {
  const Smoothed& s = two_legs_reference_grid();
  const GridSpec& g = s.nn.grid;
  const size_t nvox = g.voxels();
  const int y = static_cast<int>(std::lround((-0.35f - g.lo[1]) / g.spacing(1)));
  const int z = static_cast<int>(std::lround((0.f - g.lo[2]) / g.spacing(2)));
  const int xa = static_cast<int>(std::lround((0.1f - g.lo[0]) / g.spacing(0)));
  const int xb = static_cast<int>(std::lround((-0.1f - g.lo[0]) / g.spacing(0)));
  float max_jump = 0.f, max_jump_nn = 0.f;
  int crossing = -1;
  for (int x = xa; x > xb; --x) {
    const float a = s.w[1 * nvox + g.index(x, y, z)], b = s.w[1 * nvox + g.index(x - 1, y, z)];
    EXPECT_LE(b, a + 1e-4f) << "left-hip weight must not increase towards the right leg (x index " << x << ")";
    max_jump = std::max(max_jump, a - b);
    max_jump_nn = std::max(max_jump_nn, std::fabs(s.nn.weights[1 * nvox + g.index(x, y, z)] -
                                                  s.nn.weights[1 * nvox + g.index(x - 1, y, z)]));
    if (a >= 0.5f && b < 0.5f) crossing = x;
  }
  EXPECT_GT(s.w[1 * nvox + g.index(xa, y, z)], 0.99f);
  EXPECT_LT(s.w[1 * nvox + g.index(xb, y, z)], 0.01f);
  // The grid has voxels at x = +-0.0079, so the 0.5 crossing lies between them (indices 64 and 63).
  EXPECT_EQ(crossing, 64);
  EXPECT_GT(max_jump_nn, 0.99f);  // nearest-surface: a step from one leg to the other
  EXPECT_LT(max_jump, 0.25f) << "largest step between neighbouring voxels";
}

// The procedural body on a crop of the reference grid (same lattice and spacing, the lower body).
GridSpec lower_body_grid() {
  const GridSpec ref;
  const float h = ref.spacing(0), hz = ref.spacing(2);
  GridSpec g;
  g.lo = {-1.f + 41 * h, -1.f, -0.4f + 5 * hz};
  g.hi = {-1.f + 86 * h, -1.f + 80 * h, -0.4f + 45 * hz};
  g.n = {46, 81, 41};
  return g;
}
struct SmoothedBody {
  body::BodyModel body;
  Smoothed s;
};
const SmoothedBody& procedural_lower_body() {
  static const SmoothedBody sb = [] {
    SmoothedBody r;
    r.body = body::make_procedural_body();
    r.s.nn = diffuse_weights(r.body, lower_body_grid());
    r.s.w = smooth_field(test::runtime(), r.s.nn, SmootherConfig{}, &r.s.report);
    for (const SmootherLevel& l : r.s.report.levels)
      std::printf("level %dx%dx%d: %d passes, last change %.2e, energy %.5f -> %.5f, %.2f s\n", l.grid.n[0],
                  l.grid.n[1], l.grid.n[2], l.passes, l.last_change, l.energy.front().second, l.energy.back().second,
                  l.seconds);
    return r;
  }();
  return sb;
}

// Between the procedural thighs at y = -0.3, z = 0 (a 6 cm gap): along the voxel row from the left
// thigh's innermost inside voxel to the right one's, the left-minus-right hip weight falls monotonically,
// changes sign between the two middle voxels, and moves by less than a stated step between neighbours,
// where the nearest-surface field jumps from one leg to the other. (Inside the thighs both fields are
// the pinned nearest-surface weights.)
TEST(FieldSmoother, ProceduralBodyBlendsBetweenTheThighs) {
  const SmoothedBody& sb = procedural_lower_body();
  const Smoothed& s = sb.s;
  const GridSpec& g = s.nn.grid;
  const size_t nvox = g.voxels();
  auto idx = [&](int axis, float c) { return static_cast<int>(std::lround((c - g.lo[axis]) / g.spacing(axis))); };
  const int y = idx(1, -0.3f), z = idx(2, 0.f), mid = idx(0, 0.f);
  int xa = mid, xb = mid - 1;  // walk out from the middle to the first inside voxel on each side
  while (xa < g.n[0] - 1 && !s.nn.inside[g.index(xa, y, z)]) ++xa;
  while (xb > 0 && !s.nn.inside[g.index(xb, y, z)]) --xb;
  ASSERT_TRUE(s.nn.inside[g.index(xa, y, z)] && s.nn.inside[g.index(xb, y, z)]);
  EXPECT_GE(xa - xb, 4) << "the thighs are apart at this height";
  auto lr = [&](const std::vector<float>& w, int x) {
    const size_t v = g.index(x, y, z);
    return w[1 * nvox + v] - w[2 * nvox + v];  // left_hip - right_hip
  };
  float max_jump = 0.f, max_jump_nn = 0.f;
  int sign_change = -1;
  for (int x = xa; x > xb; --x) {
    const float a = lr(s.w, x), b = lr(s.w, x - 1);
    EXPECT_LE(b, a + 1e-4f) << "x index " << x;
    max_jump = std::max(max_jump, a - b);
    max_jump_nn = std::max(max_jump_nn, std::fabs(lr(s.nn.weights, x) - lr(s.nn.weights, x - 1)));
    if (a > 0.f && b <= 0.f) sign_change = x;
  }
  EXPECT_EQ(sign_change, mid) << "the blend is centred between the legs";
  std::printf("procedural thighs (%d voxels apart): largest left-right step %.3f (nearest-surface %.3f)\n", xa - xb,
              max_jump, max_jump_nn);
  EXPECT_GT(max_jump_nn, 0.8f);
  EXPECT_LT(max_jump, 0.35f);
}

// On the body surface the field (trilinear between voxels) stays close to the body's own weights.
TEST(FieldSmoother, StaysCloseToTheBodyWeightsOnItsSurface) {
  const SmoothedBody& sb = procedural_lower_body();
  const body::BodyModel& body = sb.body;
  const GridSpec& g = sb.s.nn.grid;
  const int J = body.num_joints, n = 4000;
  std::mt19937 gen(5);
  std::uniform_int_distribution<int> face(0, body.num_faces() - 1);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<float> pts(3 * n), ref(J * n), out(J * n);
  int i = 0;
  while (i < n) {
    const int f = face(gen);
    float a = u(gen), b = u(gen);
    if (a + b > 1.f) a = 1.f - a, b = 1.f - b;
    const float bc[3] = {1.f - a - b, a, b};
    float p[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) p[k] += bc[c] * body.vertices[body.faces[f * 3 + c] * 3 + k];
    bool in_grid = true;
    for (int k = 0; k < 3; ++k) in_grid = in_grid && p[k] >= g.lo[k] && p[k] <= g.hi[k];
    if (!in_grid) continue;  // the crop holds the lower body only
    for (int k = 0; k < 3; ++k) pts[k * n + i] = p[k];
    for (int j = 0; j < J; ++j) {
      ref[j * n + i] = 0.f;
      for (int c = 0; c < 3; ++c) ref[j * n + i] += bc[c] * body.weights[body.faces[f * 3 + c] * J + j];
    }
    ++i;
  }
  std::vector<float> nn_out(J * n);
  query_field_host(g, J, sb.s.w.data(), pts.data(), n, n, out.data());
  query_field_host(g, J, sb.s.nn.weights.data(), pts.data(), n, n, nn_out.data());
  double mean = 0.0, worst = 0.0, mean_nn = 0.0;
  for (int q = 0; q < n; ++q) {
    double l1 = 0.0, l1n = 0.0;
    for (int j = 0; j < J; ++j) {
      l1 += std::fabs(out[j * n + q] - ref[j * n + q]);
      l1n += std::fabs(nn_out[j * n + q] - ref[j * n + q]);
    }
    mean += l1 / n;
    mean_nn += l1n / n;
    worst = std::max(worst, l1);
  }
  std::printf("surface L1 to the body weights: smoothed mean %.4f max %.4f; nearest-surface mean %.4f\n", mean, worst,
              mean_nn);
  // Not zero: trilinear lookups on the surface use free voxels just outside it, which blend (by design)
  // where the surface weights meet other parts' weights: the crotch and inner thighs give the worst cases.
  EXPECT_LT(mean, 0.1) << "mean L1 distance (sum over joints) to the body weights over surface samples";
  EXPECT_LT(worst, 0.6) << "worst L1 distance";
}

}  // namespace
}  // namespace skirt::field
