// grid_sample.hpp: bilinear sampling of NCHW feature maps at per-point UVs, as
// torch.nn.functional.grid_sample(align_corners=True, padding_mode='zeros'), into channel-first point
// features, with the backward to the map (so both the UNet output and auto-decoded UV feature maps
// train). No gradient to the UVs: SkiRT's query UVs are fixed, so the sampler owns them, and the
// backward's texel -> point gather plan is built once per set of UVs and map size, not per call.
// Points are the merged batch layout of tensor.hpp: point j belongs to frame j / points_per_frame,
// and frame f samples map frame_map[f] (e.g. the frame's outfit, or f for per-frame UNet outputs).
#pragma once

#include <vector>

#include "nn/tensor.hpp"
#include "runtime/buffer.hpp"

namespace skirt::nn {

class GridSampler {
 public:
  // frame_map[f]: map index of frame f; points_per_frame: N of the merged layout; uv: host [2][n]
  // (rows u then v) for the n <= frames x N points sampled.
  GridSampler(Runtime& rt, const std::vector<int>& frame_map, size_t points_per_frame, const std::vector<float>& uv);
  // New UVs (same rules as the constructor's); the gather plan is rebuilt at the next backward.
  void set_uv(Runtime& rt, const std::vector<float>& uv);
  size_t points() const { return n_; }
  // out[c][j] = map[frame_map[j / N]][c](u[j], v[j]); out.c == map.c, out.n == points().
  void forward(Runtime& rt, const MapView& map, const PointView& out) const;
  // dmap += adjoint of the sampling applied to dout (dmap is a contiguous map view, bs = c*h*w).
  void backward(Runtime& rt, const MapView& dmap, const PointView& dout) const;

 private:
  // The texel -> (point, weight) lists for the UVs and one map size (CSR over key = map * h*w + texel).
  struct GatherPlan {
    size_t maps = 0, h = 0, w = 0;
    Buffer start, point, weight;  // start: keys + 1 ints; point (int) and weight (float) per entry
  };
  const GatherPlan& plan(Runtime& rt, const MapView& dmap) const;
  void check(const MapView& map, const PointView& pts) const;

  Buffer frame_map_, uv_;
  std::vector<int> host_map_;
  size_t ppf_, n_ = 0;
  mutable GatherPlan plan_;
};

}  // namespace skirt::nn
