// grid_sample.hpp: bilinear sampling of NCHW feature maps at per-point UVs, as
// torch.nn.functional.grid_sample(align_corners=True, padding_mode='zeros'), into channel-first
// point features, with the backward to the map (so both the UNet output and auto-decoded UV
// feature maps train). No gradient to the UVs (the query UVs are fixed in SkiRT).
// Points are the merged batch layout of tensor.hpp: point j belongs to frame j / points_per_frame,
// and frame f samples map frame_map[f] (e.g. the frame's outfit, or f for per-frame UNet outputs).
#pragma once

#include <vector>

#include "nn/tensor.hpp"
#include "runtime/buffer.hpp"

namespace skirt::nn {

class GridSampler {
 public:
  // frame_map[f]: map index (< maps.b) of frame f; points_per_frame: N of the merged layout.
  GridSampler(Runtime& rt, const std::vector<int>& frame_map, size_t points_per_frame);
  // out[c][j] = map[frame_map[j / N]][c](uv[0][j], uv[1][j]); out.c == map.c, uv has 2 rows.
  void forward(Runtime& rt, const MapView& map, const PointView& uv, const PointView& out) const;
  // dmap += adjoint of the sampling applied to dout (dmap is a contiguous map view, bs = c*h*w).
  void backward(Runtime& rt, const MapView& dmap, const PointView& uv, const PointView& dout) const;

 private:
  // The texel -> (point, weight) lists for one set of UVs and map size (CSR over key = map * h*w + texel).
  struct GatherPlan {
    std::vector<float> uv;  // the UVs it was built for, rows u then v
    size_t n = 0, maps = 0, h = 0, w = 0;
    Buffer start, point, weight;  // start: keys + 1 ints; point (int) and weight (float) per entry
  };
  const GatherPlan& plan(Runtime& rt, const MapView& dmap, const PointView& uv) const;

  Buffer frame_map_;
  std::vector<int> host_map_;
  size_t ppf_;
  mutable GatherPlan plan_;
};

}  // namespace skirt::nn
