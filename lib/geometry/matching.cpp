// matching.cpp: the two-way nearest-neighbour matching of a Chamfer step.
#include "geometry/matching.hpp"

#include "base/error.hpp"

namespace skirt::geometry {

void ChamferMatch::update(Runtime& rt, const PointBatch& pred, const PointBatch& scan, const GridOptions& options) {
  validate(pred, "ChamferMatch: pred");
  validate(scan, "ChamferMatch: scan");
  require_same_frames(pred, scan, false, "ChamferMatch");
  pred_grid.build(rt, pred, options);
  scan_grid.build(rt, scan, options);
  scan_grid.nearest(rt, pred_grid, pred_to_scan, pred_to_scan_d2);
  pred_grid.nearest(rt, scan_grid, scan_to_pred, scan_to_pred_d2);
}

}  // namespace skirt::geometry
