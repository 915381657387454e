// test_geometry_nn.cpp: device nearest neighbours (uniform grid and brute force) against FLANN and a
// double-precision brute force on random and adversarial sets; kNN radii; error handling.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "base/error.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/nn_reference.hpp"
#include "geometry/point_batch.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

namespace skirt::geometry {
namespace {

using Frames = std::vector<std::vector<float>>;

std::vector<float> uniform_cloud(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f) {
  return test::random_floats(3 * n, seed, lo, hi);
}

// Points on a unit sphere plus a little noise (a closed surface, like a scan).
std::vector<float> sphere_cloud(size_t n, uint32_t seed, float radius = 0.5f) {
  std::mt19937 g(seed);
  std::normal_distribution<float> nd(0.f, 1.f);
  std::vector<float> v(3 * n);
  for (size_t i = 0; i < n; ++i) {
    float x = nd(g), y = nd(g), z = nd(g);
    const float r = radius / std::sqrt(x * x + y * y + z * z + 1e-12f);
    v[3 * i] = x * r + 0.2f;
    v[3 * i + 1] = y * r - 0.1f;
    v[3 * i + 2] = z * r * 0.6f;
  }
  return v;
}

double exact_d2(const std::vector<float>& t, int j, const std::vector<float>& q, size_t i) {
  double s = 0;
  for (int c = 0; c < 3; ++c) {
    const double e = static_cast<double>(t[3 * j + c]) - q[3 * i + c];
    s += e * e;
  }
  return s;
}

// CPU brute-force minimum squared distance of every query, per frame.
std::vector<std::vector<float>> reference_d2(const Frames& targets, const Frames& queries) {
  std::vector<std::vector<float>> out(targets.size());
  for (size_t f = 0; f < targets.size(); ++f) {
    std::vector<int> ri;
    nearest_brute_cpu(targets[f], queries[f], ri, out[f]);
  }
  return out;
}

// Device results (idx, d2 per frame at [f*qpad + i]) must be a nearest point up to fp32 rounding:
// the returned index's exact distance equals the true minimum, and d2 matches it.
void expect_nearest(const Frames& targets, const Frames& queries, const std::vector<std::vector<float>>& ref,
                    const std::vector<int>& idx, const std::vector<float>& d2, int qpad, const char* what) {
  int bad = 0;
  for (size_t f = 0; f < targets.size(); ++f) {
    double scale2 = 0;
    for (float v : targets[f]) scale2 = std::max(scale2, static_cast<double>(v) * v);
    for (float v : queries[f]) scale2 = std::max(scale2, static_cast<double>(v) * v);
    const double tol_abs = 1e-6 * scale2 + 1e-30;
    for (size_t i = 0; i < queries[f].size() / 3; ++i) {
      const int j = idx[f * qpad + i];
      const bool in_range = j >= 0 && static_cast<size_t>(j) < targets[f].size() / 3;
      const double dj = in_range ? exact_d2(targets[f], j, queries[f], i) : 1e300;
      const double dmin = ref[f][i];
      const bool ok =
          in_range && dj <= dmin * (1 + 1e-5) + tol_abs && std::fabs(d2[f * qpad + i] - dj) <= 1e-5 * dj + tol_abs;
      if (!ok && bad++ < 5)
        ADD_FAILURE() << what << ": frame " << f << " query " << i << " got " << j << " (d2 " << d2[f * qpad + i]
                      << ", exact " << dj << ") expected d2 " << dmin;
    }
  }
  EXPECT_EQ(bad, 0) << what;
}

struct NnRun {
  std::vector<int> idx;
  std::vector<float> d2;
};

NnRun grid_nearest(const PointBatch& targets, const PointBatch& queries, float cells_per_point = 3.f) {
  Runtime& rt = test::runtime();
  PointGrid grid;
  grid.build(rt, targets, GridOptions{cells_per_point});
  Buffer idx, d2;
  grid.nearest(rt, queries, idx, d2);
  NnRun r;
  r.idx.resize(static_cast<size_t>(queries.frames) * queries.pad);
  r.d2.resize(r.idx.size());
  idx.read(rt, r.idx.data(), r.idx.size() * sizeof(int));
  d2.read(rt, r.d2.data(), r.d2.size() * sizeof(float));
  return r;
}

NnRun brute_nearest(const PointBatch& targets, const PointBatch& queries) {
  Runtime& rt = test::runtime();
  Buffer idx, d2;
  nearest_brute(rt, queries, targets, idx, d2);
  NnRun r;
  r.idx.resize(static_cast<size_t>(queries.frames) * queries.pad);
  r.d2.resize(r.idx.size());
  idx.read(rt, r.idx.data(), r.idx.size() * sizeof(int));
  d2.read(rt, r.d2.data(), r.d2.size() * sizeof(float));
  return r;
}

// Grid (two cell densities) and brute force on device against the CPU brute force, both layouts.
void check_all(const Frames& targets, const Frames& queries, const char* what) {
  Runtime& rt = test::runtime();
  const auto ref = reference_d2(targets, queries);
  for (BatchLayout layout : {BatchLayout::kFrameMajor, BatchLayout::kChannelMajor}) {
    const PointBatch t = PointBatch::upload(rt, targets, layout);
    const PointBatch q = PointBatch::upload(rt, queries, layout);
    for (float cpp : {0.5f, 3.f}) {
      const NnRun g = grid_nearest(t, q, cpp);
      expect_nearest(targets, queries, ref, g.idx, g.d2, q.pad, what);
    }
    const NnRun b = brute_nearest(t, q);
    expect_nearest(targets, queries, ref, b.idx, b.d2, q.pad, what);
    // Queries taken in their own grid's cell order give the same results as in point order.
    PointGrid tg, qg;
    tg.build(rt, t);
    qg.build(rt, q);
    Buffer i1, d1, i2, d2;
    tg.nearest(rt, q, i1, d1);
    tg.nearest(rt, qg, i2, d2);
    std::vector<int> a(static_cast<size_t>(q.frames) * q.pad), c(a.size());
    i1.read(rt, a.data(), a.size() * sizeof(int));
    i2.read(rt, c.data(), c.size() * sizeof(int));
    for (int f = 0; f < q.frames; ++f)
      for (int i = 0; i < q.counts[f]; ++i) ASSERT_EQ(a[f * q.pad + i], c[f * q.pad + i]) << what << " sorted order";
  }
}

TEST(GeometryNn, RandomCubeMatchesBruteForceAndFlann) {
  Runtime& rt = test::runtime();
  const Frames targets = {uniform_cloud(3000, 1), uniform_cloud(2500, 2)};
  const Frames queries = {uniform_cloud(2000, 3, -1.2f, 1.2f), uniform_cloud(2100, 4)};
  check_all(targets, queries, "random cube");
  // FLANN exact kd-tree gives the same distances.
  const PointBatch t = PointBatch::upload(rt, targets), q = PointBatch::upload(rt, queries);
  const NnRun g = grid_nearest(t, q);
  for (size_t f = 0; f < targets.size(); ++f) {
    FlannIndex index(targets[f]);
    std::vector<int> fi;
    std::vector<float> fd;
    index.knn(queries[f], 1, fi, fd, 2);
    for (size_t i = 0; i < fi.size(); ++i) ASSERT_NEAR(g.d2[f * q.pad + i], fd[i], 1e-6f + 1e-5f * fd[i]) << i;
  }
}

TEST(GeometryNn, SurfaceSamplesBothDirections) {
  const Frames a = {sphere_cloud(4000, 5), sphere_cloud(3000, 6), sphere_cloud(1000, 7)};
  const Frames b = {sphere_cloud(3500, 8, 0.52f), sphere_cloud(3200, 9, 0.48f), sphere_cloud(1500, 10)};
  check_all(a, b, "surface a->b");
  check_all(b, a, "surface b->a");
}

// Training-sized frame with the default grid: 48k noisy surface queries against 40k surface points,
// both directions, distances equal to FLANN's exact kd-tree.
TEST(GeometryNn, TrainingSizedFrameMatchesFlann) {
  Runtime& rt = test::runtime();
  std::vector<float> pred = sphere_cloud(47911, 40), scan = sphere_cloud(40000, 41, 0.51f);
  const std::vector<float> noise = test::random_floats(pred.size(), 42, -0.004f, 0.004f);
  for (size_t i = 0; i < pred.size(); ++i) pred[i] += noise[i];
  const PointBatch pb = PointBatch::upload(rt, {pred}), sb = PointBatch::upload(rt, {scan});
  PointGrid pg, sg;
  pg.build(rt, pb);
  sg.build(rt, sb);
  Buffer i1, d1, i2, d2;
  sg.nearest(rt, pg, i1, d1);
  pg.nearest(rt, sg, i2, d2);
  const std::vector<float> p2s = d1.to_vector(rt), s2p = d2.to_vector(rt);
  std::vector<int> fi;
  std::vector<float> fd;
  FlannIndex(scan).knn(pred, 1, fi, fd, 2);
  for (size_t i = 0; i < fd.size(); ++i) ASSERT_NEAR(p2s[i], fd[i], 1e-6f * fd[i] + 1e-12f) << i;
  FlannIndex(pred).knn(scan, 1, fi, fd, 2);
  for (size_t i = 0; i < fd.size(); ++i) ASSERT_NEAR(s2p[i], fd[i], 1e-6f * fd[i] + 1e-12f) << i;
}

TEST(GeometryNn, DuplicatesAndQueriesOnPoints) {
  std::vector<float> base = uniform_cloud(300, 11);
  std::vector<float> dup;
  for (int rep = 0; rep < 4; ++rep) dup.insert(dup.end(), base.begin(), base.end());
  // Queries exactly on the points (distance 0) and random ones.
  std::vector<float> q = base;
  const std::vector<float> extra = uniform_cloud(200, 12);
  q.insert(q.end(), extra.begin(), extra.end());
  check_all({dup}, {q}, "duplicates");
  // All points identical: one cell.
  std::vector<float> same(3 * 500, 0.25f);
  check_all({same}, {uniform_cloud(100, 13)}, "identical points");
}

TEST(GeometryNn, ClusterInOneCellWithFarOutliers) {
  // 800 points within 1e-4 of a centre plus two outliers 1e3 away: the cluster falls into one cell.
  std::vector<float> t = uniform_cloud(800, 14, 0.3f, 0.3001f);
  for (float v : {1000.f, -1000.f, 500.f, -900.f, 20.f, 1000.f}) t.push_back(v);
  std::vector<float> q = uniform_cloud(300, 15, 0.29f, 0.31f);
  for (float v : {2000.f, 0.f, 0.f, -5000.f, -5000.f, 7000.f, 0.3f, 0.3f, 1e4f}) q.push_back(v);
  check_all({t}, {q}, "cluster + outliers");
}

TEST(GeometryNn, DegenerateShapesPlaneLineAndSinglePoint) {
  std::vector<float> plane = uniform_cloud(1500, 16);
  for (size_t i = 0; i < 1500; ++i) plane[3 * i + 2] = 0.5f;
  std::vector<float> line = uniform_cloud(700, 17);
  for (size_t i = 0; i < 700; ++i) line[3 * i + 1] = line[3 * i + 2] = -0.2f;
  const std::vector<float> single = {0.1f, 0.2f, 0.3f};
  // Two points spanning a cube: with one target cell every axis is "thin", the sizing must still fit.
  check_all({{0.f, 0.f, 0.f, 1.f, 1.f, 1.f}}, {uniform_cloud(64, 21, -0.5f, 1.5f)}, "two-point cube");
  const Frames targets = {plane, line, single};
  const Frames queries = {uniform_cloud(600, 18), uniform_cloud(500, 19), uniform_cloud(50, 20)};
  check_all(targets, queries, "plane/line/single");
}

TEST(GeometryNn, ReusedGridBuffersAcrossBuilds) {
  Runtime& rt = test::runtime();
  PointGrid grid;
  Buffer idx, d2;
  for (uint32_t seed = 30; seed < 33; ++seed) {
    const Frames t = {uniform_cloud(1200, seed)}, q = {uniform_cloud(900, seed + 100)};
    // Paddings that are not multiples of the work-group sizes (only multiples of 4 are required).
    const PointBatch tb = PointBatch::upload(rt, t, BatchLayout::kFrameMajor, 1204);
    const PointBatch qb = PointBatch::upload(rt, q, BatchLayout::kChannelMajor, 900);
    grid.build(rt, tb);
    grid.nearest(rt, qb, idx, d2);
    std::vector<int> i(qb.pad);
    std::vector<float> d(qb.pad);
    idx.read(rt, i.data(), i.size() * sizeof(int));
    d2.read(rt, d.data(), d.size() * sizeof(float));
    expect_nearest(t, q, reference_d2(t, q), i, d, qb.pad, "rebuild");
  }
}

TEST(GeometryNn, KnnRadiusMatchesCpu) {
  Runtime& rt = test::runtime();
  std::vector<float> dup = sphere_cloud(700, 21);
  dup.insert(dup.end(), dup.begin(), dup.begin() + 30);  // 10 duplicated points
  const Frames frames = {sphere_cloud(2000, 22), dup};
  const PointBatch b = PointBatch::upload(rt, frames);
  PointGrid grid;
  grid.build(rt, b);
  Buffer radius;
  grid.knn_radius(rt, b, radius, 5);
  const std::vector<float> got = radius.to_vector(rt);
  for (size_t f = 0; f < frames.size(); ++f) {
    const std::vector<float> ref = knn_radius_cpu(frames[f], 5);
    for (size_t i = 0; i < ref.size(); ++i)
      ASSERT_NEAR(got[f * b.pad + i], ref[i], 1e-5f * ref[i] + 1e-6f) << "frame " << f << " point " << i;
  }
  // The grid's own points in cell order give the same radii.
  Buffer self;
  grid.knn_radius_self(rt, self, 5);
  const std::vector<float> got_self = self.to_vector(rt);
  for (size_t f = 0; f < frames.size(); ++f)
    for (int i = 0; i < b.counts[f]; ++i) ASSERT_EQ(got_self[f * b.pad + i], got[f * b.pad + i]) << f << " " << i;
  for (int k : {2, 8}) {
    grid.knn_radius(rt, b, radius, k);
    const std::vector<float> gk = radius.to_vector(rt);
    const std::vector<float> ref = knn_radius_cpu(frames[1], k);
    for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(gk[b.pad + i], ref[i], 1e-5f * ref[i] + 1e-6f) << "k " << k;
  }
  // FLANN with k = 5 agrees (sqrt of its squared distances 1..4).
  FlannIndex index(frames[0]);
  std::vector<int> fi;
  std::vector<float> fd;
  index.knn(frames[0], 5, fi, fd, 2);
  for (size_t i = 0; i < 2000; ++i) {
    double r = 0;
    for (int k = 1; k < 5; ++k) r += std::sqrt(fd[5 * i + k]);
    ASSERT_NEAR(got[i], r / 4, 1e-5 * r + 1e-6) << i;
  }
}

TEST(GeometryNn, EmptyFramesAndMismatchesAreErrors) {
  Runtime& rt = test::runtime();
  auto code_of = [](auto&& fn) {
    try {
      fn();
    } catch (const Error& e) {
      return e.code();
    }
    return ErrorCode::kOk;
  };
  EXPECT_EQ(code_of([&] { PointBatch::upload(rt, {uniform_cloud(10, 1), {}}); }), ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { PointBatch::upload(rt, {}); }), ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { PointBatch::allocate(rt, {5, 0}); }), ErrorCode::kInvalidSize);
  // A batch whose counts were emptied after allocation.
  PointBatch b = PointBatch::upload(rt, {uniform_cloud(10, 2), uniform_cloud(12, 3)});
  PointBatch q = PointBatch::upload(rt, {uniform_cloud(10, 4)});
  PointGrid grid;
  EXPECT_EQ(code_of([&] { grid.nearest(rt, q, b.xyz, b.xyz); }), ErrorCode::kInvalidArgument);  // not built
  grid.build(rt, b);
  Buffer idx, d2;
  EXPECT_EQ(code_of([&] { grid.nearest(rt, q, idx, d2); }), ErrorCode::kInvalidSize);        // 1 frame vs 2
  EXPECT_EQ(code_of([&] { grid.knn_radius(rt, b, idx, 9); }), ErrorCode::kInvalidArgument);  // k > 8
  {
    PointBatch tiny = PointBatch::upload(rt, {uniform_cloud(3, 5)});
    PointGrid tg;
    tg.build(rt, tiny);
    EXPECT_EQ(code_of([&] { tg.knn_radius(rt, tiny, idx, 5); }), ErrorCode::kInvalidSize);  // 3 points < k
  }
  b.counts[1] = 0;
  EXPECT_EQ(code_of([&] { grid.build(rt, b); }), ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { nearest_brute(rt, q, b, idx, d2); }), ErrorCode::kInvalidSize);
  EXPECT_EQ(code_of([&] { FlannIndex empty(std::vector<float>{}); }), ErrorCode::kInvalidSize);
}

}  // namespace
}  // namespace skirt::geometry
