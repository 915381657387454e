// adaptive_weights.cpp: batch and per-frame statistics of the kNN radii and the point-adaptive weights on device.
#include "geometry/adaptive_weights.hpp"

#include <string>

#include "base/error.hpp"
#include "geometry/loss_launch.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::geometry {

void adaptive_weights_from_radii(Runtime& rt, LossWorkspace& ws, const PointBatch& layout, const Buffer& radius,
                                 AdaptiveMode mode, Buffer& weights, Buffer& frame_stats, int mean_slot, int var_slot) {
  validate(layout, "adaptive_weights: layout");
  detail::check_per_point(layout, &radius, sizeof(float), "adaptive_weights: radius");
  require(mean_slot != var_slot, ErrorCode::kInvalidArgument, "adaptive_weights: mean and variance slots coincide");
  ensure_bytes(rt, weights, static_cast<size_t>(layout.frames) * layout.pad * sizeof(float));
  // Mean, then the mean squared deviation from it (two passes each).
  for (int pass = 0; pass < 2; ++pass) {
    detail::TermLaunch t(rt, ws, TermOut{pass == 0 ? mean_slot : var_slot}, layout, 1.f, Grad{}, "adaptive_weights");
    cl_kernel k = rt.kernel("geom_loss", "skirt_geom_moment");
    set_args(k, radius, layout.counts_dev, static_cast<cl_uint>(layout.pad), ws.scalars(),
             static_cast<cl_int>(pass == 0 ? -1 : mean_slot), t.partial(), LocalMem{detail::kLossWg * sizeof(float)});
    t.run(k);
  }
  const bool binary = mode == AdaptiveMode::kBinary;
  if (!binary) {  // the smooth weights' z is normalised per frame
    ensure_bytes(rt, frame_stats, static_cast<size_t>(layout.frames) * 2 * sizeof(float));
    cl_kernel m = rt.kernel("geom_reduce", "skirt_geom_frame_moments");
    set_args(m, radius, layout.counts_dev, static_cast<cl_uint>(layout.pad), frame_stats,
             LocalMem{detail::kReduceWg * sizeof(float)});
    launch1d(rt, m, static_cast<size_t>(layout.frames) * detail::kReduceWg, detail::kReduceWg);
  }
  cl_kernel k = rt.kernel("geom_reduce", "skirt_geom_adaptive_weights");
  set_args(k, radius, layout.counts_dev, static_cast<cl_uint>(layout.pad), ws.scalars(),
           static_cast<cl_uint>(mean_slot), static_cast<cl_uint>(var_slot),
           static_cast<cl_float>(layout.total_points()), static_cast<cl_int>(binary ? 1 : 0),
           binary ? ws.dummy() : frame_stats, weights);
  launch2d(rt, k, layout.pad, layout.frames, 64, 1);
}

void point_adaptive_weights(Runtime& rt, LossWorkspace& ws, PointGrid& grid, const PointBatch& pred, AdaptiveMode mode,
                            Buffer& radius, Buffer& weights, Buffer& frame_stats, int mean_slot, int var_slot,
                            const GridOptions& options) {
  grid.build(rt, pred, options);
  grid.knn_radius_self(rt, radius);
  adaptive_weights_from_radii(rt, ws, pred, radius, mode, weights, frame_stats, mean_slot, var_slot);
}

}  // namespace skirt::geometry
