// metrics.cpp: CD and NML on device from the grid nearest neighbours and the loss kernels.
#include "geometry/metrics.hpp"

#include "geometry/losses.hpp"
#include "geometry/matching.hpp"
#include "runtime/runtime.hpp"

namespace skirt::geometry {

Metrics evaluate_metrics(Runtime& rt, const PointBatch& pred, const Buffer& pred_normals, const PointBatch& scan,
                         const Buffer& scan_normals, const GridOptions& options) {
  validate(pred, "evaluate_metrics: pred");
  validate(scan, "evaluate_metrics: scan");
  require_same_frames(pred, scan, false, "evaluate_metrics");
  ChamferMatch match;
  match.update(rt, pred, scan, options);
  const Buffer& s2p_idx = match.scan_to_pred;
  const Buffer& p2s_idx = match.pred_to_scan;

  const size_t frames = static_cast<size_t>(pred.frames);
  LossWorkspace ws(rt, 3);
  Buffer f_s2m(rt, frames * sizeof(float)), f_m2s(rt, frames * sizeof(float)), f_nml(rt, frames * sizeof(float));
  loss_s2m(rt, ws, TermOut{0, Reduction::kMeanOfFrameMeans, &f_s2m}, scan, pred, s2p_idx, nullptr, Grad{});
  loss_m2s_plane(rt, ws, TermOut{1, Reduction::kMeanOfFrameMeans, &f_m2s}, pred, scan, scan_normals, p2s_idx, nullptr,
                 Grad{});
  loss_normal_l1(rt, ws, TermOut{2, Reduction::kMeanOfFrameMeans, &f_nml}, pred, pred_normals, scan, scan_normals,
                 p2s_idx, nullptr, Grad{});
  const std::vector<float> s = f_s2m.to_vector(rt), m = f_m2s.to_vector(rt), n = f_nml.to_vector(rt);
  Metrics out;
  for (size_t f = 0; f < frames; ++f) {
    out.s2m_frames.push_back(s[f]);
    out.m2s_frames.push_back(m[f]);
    out.nml_frames.push_back(n[f]);
    out.cd_frames.push_back(static_cast<double>(s[f]) + m[f]);
    out.s2m += s[f] / static_cast<double>(frames);
    out.m2s += m[f] / static_cast<double>(frames);
    out.nml += n[f] / static_cast<double>(frames);
  }
  out.cd = out.s2m + out.m2s;
  return out;
}

}  // namespace skirt::geometry
