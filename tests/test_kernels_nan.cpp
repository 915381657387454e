// test_kernels_nan.cpp: kernels that index by a computed index stay in bounds when the data is NaN/Inf
// (issue 16, item 6). The nearest-neighbour searches return -1 for a NaN query; the loss kernels once
// read pred[-1] with it (a SEGV in a PoCL worker from `skirt eval` on a NaN avatar). Now such a term is
// NaN, as in the CPU reference, and adds no gradient. grid_sample's taps from floor() of NaN/Inf UVs are
// clamped to the zero-padding region before the int conversion.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "geometry/loss_reference.hpp"
#include "geometry/losses.hpp"
#include "geometry/metrics.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"
#include "nn/grid_sample.hpp"
#include "nn/tensor.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

namespace skirt {
namespace {

using geometry::HostFrames;
using geometry::HostIndex;
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

Buffer upload_index(Runtime& rt, const geometry::PointBatch& b, const HostIndex& idx) {
  std::vector<int> v(static_cast<size_t>(b.frames) * b.pad, 0);
  for (int f = 0; f < b.frames; ++f) std::copy(idx[f].begin(), idx[f].end(), v.begin() + f * b.pad);
  Buffer out(rt, v.size() * sizeof(int));
  out.write(rt, v.data(), v.size() * sizeof(int));
  return out;
}

HostFrames unit_z(size_t n) {
  std::vector<float> v(3 * n, 0.f);
  for (size_t i = 0; i < n; ++i) v[3 * i + 2] = 1.f;
  return {v};
}

// Indices outside the other set (-1 and n, as a search gives for a NaN query or as damage would) read
// nothing; the term is NaN exactly when the reference says so, and every finite term still matches.
TEST(KernelsNan, LossTermsWithOutOfRangeIndicesAreNanNotOutOfBounds) {
  using namespace geometry;
  Runtime& rt = test::runtime();
  const HostFrames pred = {test::random_floats(3 * 40, 1)}, scan = {test::random_floats(3 * 50, 2)};
  const HostFrames pn = unit_z(40), sn = unit_z(50);
  const PointBatch pb = PointBatch::upload(rt, pred), sb = PointBatch::upload(rt, scan);
  const Buffer pnb = upload_field(rt, pb, pn, 3), snb = upload_field(rt, sb, sn, 3);
  LossWorkspace ws(rt, 4);
  for (const int past : {-1, 0, 100000}) {  // -1: "no nearest point"; else that far past the end
    HostIndex s2p = nearest_ref(pred, scan), p2s = nearest_ref(scan, pred);
    s2p[0][7] = past < 0 ? -1 : 40 + past;  // 40 predictions
    p2s[0][3] = past < 0 ? -1 : 50 + past;  // 50 scan points
    const Buffer s2pb = upload_index(rt, sb, s2p), p2sb = upload_index(rt, pb, p2s);
    Buffer g(rt, pb.field_floats(3) * sizeof(float));
    g.fill(rt, 0.f);
    loss_s2m(rt, ws, TermOut{0}, sb, pb, s2pb, nullptr, Grad{&g, 1.f});
    loss_m2s_plane(rt, ws, TermOut{1}, pb, sb, snb, p2sb, nullptr, Grad{});
    loss_normal_l1(rt, ws, TermOut{2}, pb, pnb, sb, snb, p2sb, nullptr, Grad{});
    const std::vector<float> v = ws.read(rt);
    EXPECT_TRUE(std::isnan(v[0])) << "s2m with index " << s2p[0][7];
    EXPECT_TRUE(std::isnan(v[1])) << "m2s with index " << p2s[0][3];
    EXPECT_TRUE(std::isnan(v[2])) << "normal with index " << p2s[0][3];
    EXPECT_TRUE(std::isnan(s2m_ref(scan, pred, s2p, nullptr, Reduction::kMeanOverPoints).value));
    EXPECT_TRUE(std::isnan(m2s_plane_ref(pred, scan, sn, p2s, nullptr, Reduction::kMeanOverPoints).value));
    EXPECT_TRUE(std::isnan(normal_l1_ref(pn, sn, p2s, nullptr, Reduction::kMeanOverPoints).value));
    // The other points' gradient is the reference's (nothing scattered through the bad index).
    const RefTerm ref = s2m_ref(scan, pred, s2p, nullptr, Reduction::kMeanOverPoints);
    const HostFrames got = download_field(rt, pb, g, 3);
    for (size_t i = 0; i < got[0].size(); ++i) {
      ASSERT_TRUE(std::isfinite(got[0][i])) << i;
      // The reference's divisor counts every point; so does the kernel's.
      EXPECT_NEAR(got[0][i], ref.grad[0][i], 1e-5 + 1e-4 * std::fabs(ref.grad[0][i])) << i;
    }
  }
}

// The end-to-end path of the report: one NaN (or Inf) prediction through the grid search (which gives it
// index -1) and the metric kernels: a non-finite metric, no read out of bounds.
TEST(KernelsNan, MetricsOfACloudWithANanPointAreNanAndInBounds) {
  using namespace geometry;
  Runtime& rt = test::runtime();
  const HostFrames scan = {test::random_floats(3 * 300, 4)}, sn = unit_z(300);
  for (const float bad : {kNan, kInf, -kInf}) {
    HostFrames pred = {test::random_floats(3 * 200, 3)};
    const HostFrames pn = unit_z(200);
    const PointBatch sb = PointBatch::upload(rt, scan);
    const Buffer snb = upload_field(rt, sb, sn, 3);
    {
      const PointBatch pb = PointBatch::upload(rt, pred);
      const Metrics ok = evaluate_metrics(rt, pb, upload_field(rt, pb, pn, 3), sb, snb);
      ASSERT_TRUE(std::isfinite(ok.cd));
    }
    for (int c = 0; c < 3; ++c) pred[0][3 * 17 + c] = bad;  // every coordinate of one point
    const PointBatch pb = PointBatch::upload(rt, pred);
    const Metrics m = evaluate_metrics(rt, pb, upload_field(rt, pb, pn, 3), sb, snb);
    EXPECT_FALSE(std::isfinite(m.cd)) << "bad value " << bad;
  }
}

// grid_sample at NaN, +-Inf and huge UVs: zero (the padding), no gradient, other points unchanged.
TEST(KernelsNan, GridSampleAtNonFiniteUvsReadsPaddingOnly) {
  using namespace nn;
  Runtime& rt = test::runtime();
  const size_t C = 3, H = 5, W = 6, N = 8;
  MapTensor map(rt, 1, C, H, W), dmap(rt, 1, C, H, W);
  upload(rt, map.view(), test::random_floats(C * H * W, 5));
  std::vector<float> uv = test::random_floats(2 * N, 6, -0.9f, 0.9f);
  const float bad_u[4] = {kNan, kInf, -kInf, 3e38f};
  for (int k = 0; k < 4; ++k) uv[k] = bad_u[k], uv[N + k] = k == 3 ? -3e38f : 0.f;
  PointTensor out(rt, C, N), dout(rt, C, N);
  GridSampler gs(rt, {0}, N, uv);
  gs.forward(rt, map.view(), out.view());
  const std::vector<float> o = out.download(rt);
  for (size_t c = 0; c < C; ++c)
    for (size_t j = 0; j < N; ++j) {
      ASSERT_TRUE(std::isfinite(o[c * N + j])) << c << " " << j;
      if (j < 4) EXPECT_EQ(o[c * N + j], 0.f) << "bad uv " << j;
    }
  // Backward: the dmap from all points equals the dmap from the good points alone.
  std::vector<float> d(C * N, 1.f), d_good = d;
  for (size_t c = 0; c < C; ++c)
    for (size_t j = 0; j < 4; ++j) d_good[c * N + j] = 0.f;
  dout.upload(rt, d);
  gs.backward(rt, dmap.view(), dout.view());
  const std::vector<float> all = download(rt, dmap.view());
  dmap.buf.fill(rt, 0.f);
  dout.upload(rt, d_good);
  gs.backward(rt, dmap.view(), dout.view());
  const std::vector<float> good = download(rt, dmap.view());
  for (size_t i = 0; i < all.size(); ++i) EXPECT_NEAR(all[i], good[i], 1e-6) << i;
}

}  // namespace
}  // namespace skirt
