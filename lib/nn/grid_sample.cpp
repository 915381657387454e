// grid_sample.cpp: host side of the grid-sample kernels in kernels/nn_sample.cl.
#include "nn/grid_sample.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr size_t kGatherChannels = 16;  // channels per work-item of the gather (GS_CB in nn_sample.cl)
}  // namespace

GridSampler::GridSampler(Runtime& rt, const std::vector<int>& frame_map, size_t points_per_frame,
                         const std::vector<float>& uv)
    : host_map_(frame_map), ppf_(points_per_frame) {
  require(!frame_map.empty() && points_per_frame > 0, ErrorCode::kInvalidArgument,
          "GridSampler: needs at least one frame and points_per_frame > 0");
  frame_map_ = Buffer(rt, frame_map.size() * sizeof(int));
  frame_map_.write(rt, frame_map.data(), frame_map.size() * sizeof(int));
  set_uv(rt, uv);
}

void GridSampler::set_uv(Runtime& rt, const std::vector<float>& uv) {
  const size_t n = uv.size() / 2;
  require(uv.size() % 2 == 0 && n > 0, ErrorCode::kInvalidSize, "GridSampler: uv must be [2][n] with n > 0");
  require(n <= host_map_.size() * ppf_, ErrorCode::kInvalidSize,
          "GridSampler: " + std::to_string(n) + " points but only " + std::to_string(host_map_.size()) + " frames of " +
              std::to_string(ppf_));
  require(4 * n < (size_t(1) << 31), ErrorCode::kInvalidSize, "GridSampler: too many points for the gather plan");
  if (n != n_) uv_ = Buffer(rt, uv.size() * sizeof(float));
  uv_.write(rt, uv.data(), uv.size() * sizeof(float));
  n_ = n;
  plan_ = GatherPlan{};
}

void GridSampler::check(const MapView& map, const PointView& pts) const {
  require(map.bs == map.c * map.hw(), ErrorCode::kInvalidArgument, "GridSampler: the map view must be contiguous");
  require(pts.n == n_ && pts.c == map.c, ErrorCode::kInvalidSize,
          "GridSampler: the point features must have one column per UV and as many rows as the map has channels");
  for (int m : host_map_)
    require(m >= 0 && static_cast<size_t>(m) < map.b, ErrorCode::kInvalidArgument,
            "GridSampler: frame_map entry " + std::to_string(m) + " outside [0, " + std::to_string(map.b) + ")");
}

void GridSampler::forward(Runtime& rt, const MapView& map, const PointView& out) const {
  check(map, out);
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_forward");
  set_args(k, map.mem, u32(map.off), u32(map.c), u32(map.h), u32(map.w), uv_, 0u, u32(n_), frame_map_, u32(ppf_),
           out.mem, u32(out.off), u32(out.ld), u32(n_));
  launch1d(rt, k, n_, 64);
}

// The taps come from the device (one definition of the sampling arithmetic); the host counting-sorts
// them by texel, in point order within a texel, so the gather's sums are deterministic.
const GridSampler::GatherPlan& GridSampler::plan(Runtime& rt, const MapView& dmap) const {
  GatherPlan& p = plan_;
  if (p.start && p.maps == dmap.b && p.h == dmap.h && p.w == dmap.w) return p;
  const size_t keys = dmap.b * dmap.hw();
  require(keys < (size_t(1) << 31), ErrorCode::kInvalidSize, "GridSampler: map too large for the gather plan");
  Buffer d_key(rt, 4 * n_ * sizeof(int)), d_wt(rt, 4 * n_ * sizeof(float));
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_taps");
  set_args(k, uv_, u32(n_), frame_map_, u32(ppf_), u32(dmap.w), u32(dmap.h), u32(n_), d_key, d_wt);
  launch1d(rt, k, n_, 64);
  std::vector<int> key(4 * n_);
  std::vector<float> wt(4 * n_);
  d_key.read(rt, key.data(), key.size() * sizeof(int));
  d_wt.read(rt, wt.data(), wt.size() * sizeof(float));
  std::vector<int> start(keys + 1, 0);
  for (int kk : key)
    if (kk >= 0) ++start[size_t(kk) + 1];
  for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
  const size_t entries = size_t(start.back());
  std::vector<int> point(std::max<size_t>(1, entries));
  std::vector<float> weight(std::max<size_t>(1, entries));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (size_t e = 0; e < key.size(); ++e) {
    if (key[e] < 0) continue;
    const int slot = fill[size_t(key[e])]++;
    point[slot] = int(e / 4);
    weight[slot] = wt[e];
  }
  p.start = Buffer(rt, start.size() * sizeof(int));
  p.start.write(rt, start.data(), start.size() * sizeof(int));
  p.point = Buffer(rt, point.size() * sizeof(int));
  p.point.write(rt, point.data(), point.size() * sizeof(int));
  p.weight = Buffer(rt, weight.size() * sizeof(float));
  p.weight.write(rt, weight.data(), weight.size() * sizeof(float));
  p.maps = dmap.b, p.h = dmap.h, p.w = dmap.w;
  return p;
}

void GridSampler::backward(Runtime& rt, const MapView& dmap, const PointView& dout) const {
  check(dmap, dout);
  const GatherPlan& p = plan(rt, dmap);
  const size_t keys = dmap.b * dmap.hw(), cb = div_up(dmap.c, kGatherChannels);
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_gather");
  set_args(k, dmap.mem, u32(dmap.off), u32(dmap.c), u32(dmap.hw()), u32(keys), p.start, p.point, p.weight, dout.mem,
           u32(dout.off), u32(dout.ld));
  launch2d(rt, k, keys, cb, 16, 1);
}

}  // namespace skirt::nn
