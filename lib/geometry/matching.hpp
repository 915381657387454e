// matching.hpp: both nearest-neighbour directions of a Chamfer step on device (the matching the
// s2m, m2s and normal losses and the metrics consume): grids over predictions and scan, then each
// set queried against the other in its own grid's cell order. Buffers are reused between steps.
#pragma once

#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"

namespace skirt {

class Runtime;

namespace geometry {

struct ChamferMatch {
  PointGrid pred_grid, scan_grid;
  Buffer pred_to_scan, pred_to_scan_d2;  // [frames][pred.pad]: nearest scan index, squared distance
  Buffer scan_to_pred, scan_to_pred_d2;  // [frames][scan.pad]: nearest prediction index, squared distance

  // Rebuilds both grids and both directions (enqueued only). Frame counts must match (kInvalidSize).
  void update(Runtime& rt, const PointBatch& pred, const PointBatch& scan, const GridOptions& options = {});
};

}  // namespace geometry
}  // namespace skirt
