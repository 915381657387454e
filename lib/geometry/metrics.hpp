// metrics.hpp: the paper's evaluation metrics exactly as the reference computes them (method.md §7):
//   CD  = s2m + point-to-plane m2s, per frame, averaged over frames; in m^2 (Table 1 shows CD x 1e4,
//         i.e. "x1e-4 m^2" units);
//   NML = mean over predicted points and xyz of |n_pred - n_q| (q the nearest scan point), per frame,
//         averaged over frames (Table 1 shows NML x 10, "x1e-1").
// Computed on device (grid nearest neighbours both ways and the loss kernels), read back once.
#pragma once

#include <vector>

#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"

namespace skirt {

class Runtime;

namespace geometry {

struct Metrics {
  double cd = 0, s2m = 0, m2s = 0, nml = 0;  // averages over frames
  std::vector<double> cd_frames, s2m_frames, m2s_frames, nml_frames;
  double cd_e4() const { return cd * 1e4; }    // CD in the paper's x1e-4 m^2 units
  double nml_e1() const { return nml * 1e1; }  // NML in the paper's x1e-1 units
};

// pred_normals and scan_normals are 3-channel fields of pred and scan. Frame counts must match.
Metrics evaluate_metrics(Runtime& rt, const PointBatch& pred, const Buffer& pred_normals, const PointBatch& scan,
                         const Buffer& scan_normals, const GridOptions& options = {});

}  // namespace geometry
}  // namespace skirt
