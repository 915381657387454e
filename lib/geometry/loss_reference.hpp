// loss_reference.hpp: plain C++ (double precision) references of the device losses, gradients,
// adaptive weights and metrics, on host frames of interleaved [n][C] arrays. The tests compare the
// device kernels against these; they follow losses.hpp's conventions (unweighted values, the same
// reductions, the gradient of the term itself with scale 1).
#pragma once

#include <vector>

#include "geometry/losses.hpp"

namespace skirt::geometry {

using HostFrames = std::vector<std::vector<float>>;  // per frame, interleaved [n][C]
using HostIndex = std::vector<std::vector<int>>;     // per frame, [n]

struct RefTerm {
  double value = 0;
  std::vector<double> per_frame;          // per-frame means
  std::vector<std::vector<double>> grad;  // per frame, interleaved like the differentiated input
};

// Null weight pointers mean weight 1. Indices select within the same frame of the other set; one outside
// it (-1: no nearest point, as for a NaN query) makes the term NaN, as in the kernels.
RefTerm s2m_ref(const HostFrames& scan, const HostFrames& pred, const HostIndex& nn_scan_to_pred,
                const HostFrames* scan_weight, Reduction reduction);
RefTerm m2s_plane_ref(const HostFrames& pred, const HostFrames& scan, const HostFrames& scan_normals,
                      const HostIndex& nn_pred_to_scan, const HostFrames* pred_weight, Reduction reduction);
RefTerm normal_l1_ref(const HostFrames& pred_normals, const HostFrames& scan_normals, const HostIndex& nn_pred_to_scan,
                      const HostFrames* pred_weight, Reduction reduction);
RefTerm mean_square_ref(const HostFrames& x, int channels, bool per_component, const HostFrames* weight,
                        Reduction reduction);
RefTerm mean_norm_pow_ref(const HostFrames& x, int channels, double p, const HostFrames* weight, Reduction red);
RefTerm mean_abs_ref(const HostFrames& a, const HostFrames& b, int channels, const HostFrames* weight,
                     Reduction reduction);
RefTerm latent_l2_ref(const std::vector<float>& z);

// Brute-force nearest indices per frame (targets, queries).
HostIndex nearest_ref(const HostFrames& targets, const HostFrames& queries);

// Weights from per-frame radii: threshold from whole-batch statistics, smooth z from per-frame ones,
// unbiased std (see adaptive_weights.hpp).
HostFrames adaptive_weights_ref(const HostFrames& radii, bool binary);

struct MetricsRef {
  double cd = 0, s2m = 0, m2s = 0, nml = 0;
  std::vector<double> cd_frames, nml_frames;
};
// CD and NML with brute-force matching (metrics.hpp).
MetricsRef metrics_ref(const HostFrames& pred, const HostFrames& pred_normals, const HostFrames& scan,
                       const HostFrames& scan_normals);

}  // namespace skirt::geometry
