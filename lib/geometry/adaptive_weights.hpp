// adaptive_weights.hpp: SkiRT's point-adaptive loss weights (method.md §4, get_adaptive_point_loss_weights)
// on device: d_i = mean distance to the 4 nearest other predicted points of the same frame (K = 5
// including self), then over the whole batch lambda_i = 1 if d_i < mean + 1 std else 0 (binary), or
// 2^(-z/2) with z = (d - mean)/std clamped at 20 (smooth). std is the unbiased one (torch.std).
// Mean and variance are two-pass device reductions kept in workspace slots; no host sync.
#pragma once

#include "geometry/losses.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"

namespace skirt {

class Runtime;

namespace geometry {

enum class AdaptiveMode { kBinary, kSmooth };

// Weights [frames][layout.pad] from radii [frames][layout.pad]; the batch mean of the radii goes to
// ws slot mean_slot, their (biased) variance to var_slot. Padding entries get weight 0.
void adaptive_weights_from_radii(Runtime& rt, LossWorkspace& ws, const PointBatch& layout, const Buffer& radius,
                                 AdaptiveMode mode, Buffer& weights, int mean_slot, int var_slot);

// The whole step: grid over pred (rebuilt in `grid`), K = 5 radii into `radius`, then the weights.
void point_adaptive_weights(Runtime& rt, LossWorkspace& ws, PointGrid& grid, const PointBatch& pred, AdaptiveMode mode,
                            Buffer& radius, Buffer& weights, int mean_slot, int var_slot,
                            const GridOptions& options = GridOptions{2.f});

}  // namespace geometry
}  // namespace skirt
