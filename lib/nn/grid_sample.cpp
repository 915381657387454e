// grid_sample.cpp: host side of the grid-sample kernels in kernels/nn_sample.cl.
#include "nn/grid_sample.hpp"

#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr size_t kGatherChannels = 16;  // channels per work-item of the gather (GS_CB in nn_sample.cl)
}  // namespace

GridSampler::GridSampler(Runtime& rt, const std::vector<int>& frame_map, size_t points_per_frame)
    : host_map_(frame_map), ppf_(points_per_frame) {
  require(!frame_map.empty() && points_per_frame > 0, ErrorCode::kInvalidArgument,
          "GridSampler: needs at least one frame and points_per_frame > 0");
  frame_map_ = Buffer(rt, frame_map.size() * sizeof(int));
  frame_map_.write(rt, frame_map.data(), frame_map.size() * sizeof(int));
}

namespace {
void check(const MapView& map, const PointView& uv, const PointView& pts, const std::vector<int>& fm, size_t ppf) {
  require(map.bs == map.c * map.hw(), ErrorCode::kInvalidArgument, "GridSampler: the map view must be contiguous");
  require(uv.c == 2 && uv.n == pts.n && pts.c == map.c, ErrorCode::kInvalidSize,
          "GridSampler: uv must have 2 rows and the point features as many rows as the map has channels");
  require(pts.n <= fm.size() * ppf, ErrorCode::kInvalidSize,
          "GridSampler: " + std::to_string(pts.n) + " points but only " + std::to_string(fm.size()) + " frames of " +
              std::to_string(ppf));
  for (int m : fm)
    require(m >= 0 && static_cast<size_t>(m) < map.b, ErrorCode::kInvalidArgument,
            "GridSampler: frame_map entry " + std::to_string(m) + " outside [0, " + std::to_string(map.b) + ")");
}
}  // namespace

void GridSampler::forward(Runtime& rt, const MapView& map, const PointView& uv, const PointView& out) const {
  check(map, uv, out, host_map_, ppf_);
  if (!out.n) return;
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_forward");
  set_args(k, map.mem, u32(map.off), u32(map.c), u32(map.h), u32(map.w), uv.mem, u32(uv.off), u32(uv.ld), frame_map_,
           u32(ppf_), out.mem, u32(out.off), u32(out.ld), u32(out.n));
  launch1d(rt, k, out.n, 64);
}

// Corner taps of point j as the kernels compute them (gs_taps in nn_sample.cl), in float.
namespace {
void taps(float u, float v, size_t w, size_t h, int* x0, int* y0, float* fx, float* fy) {
  const float px = std::fmin(std::fmax((u + 1.f) * 0.5f * float(w - 1), -2.f), float(w) + 1.f);
  const float py = std::fmin(std::fmax((v + 1.f) * 0.5f * float(h - 1), -2.f), float(h) + 1.f);
  const float flx = std::floor(px), fly = std::floor(py);
  *x0 = int(flx);
  *y0 = int(fly);
  *fx = px - flx;
  *fy = py - fly;
}
}  // namespace

const GridSampler::GatherPlan& GridSampler::plan(Runtime& rt, const MapView& dmap, const PointView& uv) const {
  const size_t n = uv.n, h = dmap.h, w = dmap.w, hw = h * w;
  std::vector<float> cur = download(rt, uv);  // one 8-byte-per-point read; the plan is rebuilt only if it changed
  GatherPlan& p = plan_;
  if (p.start && p.n == n && p.maps == dmap.b && p.h == h && p.w == w && p.uv == cur) return p;
  require(dmap.b * hw < (size_t(1) << 31) && 4 * n < (size_t(1) << 31), ErrorCode::kInvalidSize,
          "GridSampler: map or point count too large for the gather plan");
  // Counting sort of the (texel, point) pairs by texel key; a NaN UV clamps outside and adds nothing.
  std::vector<int> key(4 * n, -1);
  std::vector<float> wt(4 * n, 0.f);
  std::vector<int> start(dmap.b * hw + 1, 0);
  for (size_t j = 0; j < n; ++j) {
    int x0, y0;
    float fx, fy;
    taps(cur[j], cur[n + j], w, h, &x0, &y0, &fx, &fy);
    const float cw[4] = {(1.f - fx) * (1.f - fy), fx * (1.f - fy), (1.f - fx) * fy, fx * fy};
    const size_t base = size_t(host_map_[j / ppf_]) * hw;
    for (int k = 0; k < 4; ++k) {
      const int xx = x0 + (k & 1), yy = y0 + (k >> 1);
      if (xx < 0 || xx >= int(w) || yy < 0 || yy >= int(h) || cw[k] == 0.f) continue;
      key[4 * j + k] = int(base + size_t(yy) * w + size_t(xx));
      wt[4 * j + k] = cw[k];
      ++start[key[4 * j + k] + 1];
    }
  }
  for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  const size_t entries = size_t(start.back());
  std::vector<int> point(std::max<size_t>(1, entries));
  std::vector<float> weight(std::max<size_t>(1, entries));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (size_t e = 0; e < 4 * n; ++e) {  // in point order within a texel: the sums are deterministic
    if (key[e] < 0) continue;
    const int slot = fill[key[e]]++;
    point[slot] = int(e / 4);
    weight[slot] = wt[e];
  }
  p.start = Buffer(rt, start.size() * sizeof(int));
  p.start.write(rt, start.data(), start.size() * sizeof(int));
  p.point = Buffer(rt, point.size() * sizeof(int));
  p.point.write(rt, point.data(), point.size() * sizeof(int));
  p.weight = Buffer(rt, weight.size() * sizeof(float));
  p.weight.write(rt, weight.data(), weight.size() * sizeof(float));
  p.uv = std::move(cur);
  p.n = n, p.maps = dmap.b, p.h = h, p.w = w;
  return p;
}

void GridSampler::backward(Runtime& rt, const MapView& dmap, const PointView& uv, const PointView& dout) const {
  check(dmap, uv, dout, host_map_, ppf_);
  if (!dout.n) return;
  const GatherPlan& p = plan(rt, dmap, uv);
  const size_t keys = dmap.b * dmap.hw(), cb = div_up(dmap.c, kGatherChannels);
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_gather");
  set_args(k, dmap.mem, u32(dmap.off), u32(dmap.c), u32(dmap.hw()), u32(keys), p.start, p.point, p.weight, dout.mem,
           u32(dout.off), u32(dout.ld));
  launch2d(rt, k, keys, cb, 16, 1);
}

}  // namespace skirt::nn
