// grid_sample.cpp: host side of the grid-sample kernels in kernels/nn_sample.cl.
#include "nn/grid_sample.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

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

void GridSampler::backward(Runtime& rt, const MapView& dmap, const PointView& uv, const PointView& dout) const {
  check(dmap, uv, dout, host_map_, ppf_);
  if (!dout.n) return;
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_grid_sample_backward");
  set_args(k, dmap.mem, u32(dmap.off), u32(dmap.c), u32(dmap.h), u32(dmap.w), uv.mem, u32(uv.off), u32(uv.ld),
           frame_map_, u32(ppf_), dout.mem, u32(dout.off), u32(dout.ld), u32(dout.n));
  launch1d(rt, k, dout.n, 64);
}

}  // namespace skirt::nn
