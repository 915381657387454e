// adaptive_weights.hpp: SkiRT's point-adaptive loss weights (method.md §4; the reference's
// get_adaptive_point_loss_weights in lib/utils_train.py, called with use_thres) on device:
// d_i = mean distance to the 4 nearest other predicted points of the same frame (K = 5 including
// self); lambda_i = 1 where d_i < mean + 1 std over the whole batch. Elsewhere binary gives 0, smooth
// 2^(-z/2) with z = (d - mean_f)/std_f over the point's own frame, clamped at 20. Every std is the
// unbiased one (torch.std). Statistics are device reductions (batch ones in workspace slots, per-frame
// ones in a small buffer); no host sync.
#pragma once

#include "geometry/losses.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"

namespace skirt {

class Runtime;

namespace geometry {

enum class AdaptiveMode { kBinary, kSmooth };

// Weights [frames][layout.pad] from radii [frames][layout.pad]; the batch mean of the radii goes to
// ws slot mean_slot, their (biased) variance to var_slot, and in smooth mode the per-frame mean and
// biased variance to frame_stats ([frames][2], reallocated when too small). Padding entries get weight 0.
void adaptive_weights_from_radii(Runtime& rt, LossWorkspace& ws, const PointBatch& layout, const Buffer& radius,
                                 AdaptiveMode mode, Buffer& weights, Buffer& frame_stats, int mean_slot, int var_slot);

// The whole step: grid over pred (rebuilt in `grid`), K = 5 radii into `radius`, then the weights.
void point_adaptive_weights(Runtime& rt, LossWorkspace& ws, PointGrid& grid, const PointBatch& pred, AdaptiveMode mode,
                            Buffer& radius, Buffer& weights, Buffer& frame_stats, int mean_slot, int var_slot,
                            const GridOptions& options = GridOptions{2.f});

}  // namespace geometry
}  // namespace skirt
