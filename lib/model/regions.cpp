// regions.cpp: the metrics by body region (regions.hpp): nearest neighbours on the device (PointGrid),
// the per-point terms and the region sums on the host, in double precision.
#include "model/regions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"
#include "model/avatar.hpp"

namespace skirt::model {
namespace {

bool has(const std::string& s, const char* part) { return s.find(part) != std::string::npos; }

// Nearest target index of every query, per frame ([f][i]).
std::vector<std::vector<int32_t>> nearest(Runtime& rt, const std::vector<std::vector<float>>& targets,
                                          const std::vector<std::vector<float>>& queries) {
  const auto tb = geometry::PointBatch::upload(rt, targets);
  const auto qb = geometry::PointBatch::upload(rt, queries);
  geometry::PointGrid grid;
  grid.build(rt, tb);
  Buffer idx, d2;
  grid.nearest(rt, qb, idx, d2);
  std::vector<int32_t> all(static_cast<size_t>(qb.frames) * qb.pad);
  idx.read(rt, all.data(), all.size() * sizeof(int32_t));
  std::vector<std::vector<int32_t>> out(queries.size());
  for (size_t f = 0; f < queries.size(); ++f) {
    const size_t n = queries[f].size() / 3;
    out[f].assign(all.begin() + static_cast<long>(f * qb.pad), all.begin() + static_cast<long>(f * qb.pad + n));
    for (int32_t i : out[f])
      require(i >= 0 && static_cast<size_t>(i) < targets[f].size() / 3, ErrorCode::kInvalidValue,
              "region metrics: a point without a nearest neighbour (NaN coordinates?)");
  }
  return out;
}

}  // namespace

const char* region_name(Region r) {
  switch (r) {
    case Region::kTorso:
      return "torso";
    case Region::kArms:
      return "arms";
    case Region::kUpperLegs:
      return "upper_legs";
    case Region::kLowerLegs:
      return "lower_legs";
    case Region::kHead:
      return "head";
  }
  return "?";
}

Region region_of_joint(const std::string& j) {
  if (has(j, "hip")) return Region::kUpperLegs;
  if (has(j, "knee") || has(j, "ankle") || has(j, "foot") || has(j, "toe")) return Region::kLowerLegs;
  for (const char* a : {"shoulder", "elbow", "wrist", "hand", "index", "middle", "pinky", "ring", "thumb"})
    if (has(j, a)) return Region::kArms;
  if (has(j, "head") || has(j, "jaw") || has(j, "eye")) return Region::kHead;
  return Region::kTorso;  // pelvis, spine, neck, collars
}

int leg_side(const std::string& j) {
  const Region r = region_of_joint(j);
  if (r != Region::kUpperLegs && r != Region::kLowerLegs) return 0;
  return has(j, "left") ? 1 : has(j, "right") ? -1 : 0;
}

int dominant_joint(const float* w, int J, size_t stride) {
  int best = 0;
  for (int j = 1; j < J; ++j)
    if (w[static_cast<size_t>(j) * stride] > w[static_cast<size_t>(best) * stride]) best = j;
  return best;
}

RegionMetrics region_metrics(Runtime& rt, Animator& animator, const Capture& cap) {
  const int F = static_cast<int>(cap.frames.size());
  require(F > 0, ErrorCode::kInvalidSize, "region metrics: no frames");
  validate_capture(cap, "region metrics");
  const body::BodyModel& m = cap.body;
  const int J = m.num_joints, V = m.num_vertices;
  require(static_cast<int>(m.joint_names.size()) == J, ErrorCode::kInvalidArgument,
          "region metrics: the body has no joint names");
  // Region of each body vertex: that of its dominant joint.
  std::vector<int> joint_region(J), vertex_region(V);
  for (int j = 0; j < J; ++j) joint_region[j] = static_cast<int>(region_of_joint(m.joint_names[j]));
  for (int v = 0; v < V; ++v)
    vertex_region[v] = joint_region[dominant_joint(&m.weights[static_cast<size_t>(v) * J], J)];
  body::PoseBatch pb;
  pb.frames = F;
  pb.betas = cap.betas;
  bool any_trans = false;
  for (const auto& f : cap.frames) any_trans = any_trans || !f.trans.empty();
  for (const auto& f : cap.frames) {
    pb.poses.insert(pb.poses.end(), f.pose.begin(), f.pose.end());
    if (any_trans)
      f.trans.empty() ? pb.trans.insert(pb.trans.end(), 3, 0.f)
                      : pb.trans.insert(pb.trans.end(), f.trans.begin(), f.trans.end());
  }
  const body::PosedMeshes posed = body::pose_cpu(m, pb);
  std::vector<float> pts, nrm;
  animator.animate(pb.poses, pb.trans, F, pts, nrm);
  const size_t Q = static_cast<size_t>(animator.num_points());
  const std::vector<float> w = animator.skinning_weights();  // [J][Q]: predicted point i of a frame is query i
  std::vector<int> leg(J);
  for (int j = 0; j < J; ++j) leg[j] = leg_side(m.joint_names[j]);

  std::vector<std::vector<float>> bodyv(F), pred(F), pred_n(F), scan(F), scan_n(F);
  for (int f = 0; f < F; ++f) {
    bodyv[f].assign(posed.vertices.begin() + static_cast<long>(size_t(f) * V * 3),
                    posed.vertices.begin() + static_cast<long>(size_t(f + 1) * V * 3));
    pred[f].assign(pts.begin() + static_cast<long>(f * Q * 3), pts.begin() + static_cast<long>((f + 1) * Q * 3));
    pred_n[f].assign(nrm.begin() + static_cast<long>(f * Q * 3), nrm.begin() + static_cast<long>((f + 1) * Q * 3));
    scan[f] = cap.frames[f].scan_points;
    scan_n[f] = cap.frames[f].scan_normals;
  }
  const auto scan_to_pred = nearest(rt, pred, scan), pred_to_scan = nearest(rt, scan, pred);
  const auto scan_to_body = nearest(rt, bodyv, scan), pred_to_body = nearest(rt, bodyv, pred);

  RegionMetrics out;
  out.frames = F;
  std::array<double, kRegionCount> s2m{}, m2s{}, nml{}, share{}, wdist{}, blend{};
  for (int f = 0; f < F; ++f) {
    const auto &s = scan[f], &sn = scan_n[f], &p = pred[f], &pn = pred_n[f];
    const size_t ns = s.size() / 3, np = p.size() / 3;
    for (size_t i = 0; i < ns; ++i) {
      const int r = vertex_region[scan_to_body[f][i]];
      const size_t q = static_cast<size_t>(scan_to_pred[f][i]);
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += std::pow(double(s[3 * i + c]) - p[3 * q + c], 2);
      s2m[r] += d2;
      share[r] += d2 / ns / F;  // the frame's mean, averaged over frames: metrics.hpp's CD
      ++out.rows[r].scan_points;
    }
    for (size_t i = 0; i < np; ++i) {
      const int v = pred_to_body[f][i], r = vertex_region[v];
      const size_t q = static_cast<size_t>(pred_to_scan[f][i]);
      double dw = 0, left = 0, right = 0;
      for (int j = 0; j < J; ++j) {
        const double wj = w[size_t(j) * Q + i];
        dw += std::fabs(wj - m.weights[static_cast<size_t>(v) * J + j]);
        if (leg[j] > 0) left += wj;
        if (leg[j] < 0) right += wj;
      }
      wdist[r] += dw / 2;
      blend[r] += std::min(left, right) >= kLegBlendFloor;
      double res = 0, l1 = 0;
      for (int c = 0; c < 3; ++c) {
        res += (double(s[3 * q + c]) - p[3 * i + c]) * sn[3 * q + c];
        l1 += std::fabs(double(pn[3 * i + c]) - sn[3 * q + c]);
      }
      m2s[r] += res * res;
      nml[r] += l1 / 3;
      share[r] += res * res / np / F;
      out.nml += l1 / 3 / np / F;
      ++out.rows[r].pred_points;
    }
  }
  for (double v : share) out.cd += v;
  for (int r = 0; r < kRegionCount; ++r) {
    RegionRow& row = out.rows[r];
    row.s2m = row.scan_points ? s2m[r] / row.scan_points : 0;
    row.m2s = row.pred_points ? m2s[r] / row.pred_points : 0;
    row.nml = row.pred_points ? nml[r] / row.pred_points : 0;
    row.cd_share = out.cd > 0 ? share[r] / out.cd : 0;
    row.weight_distance = row.pred_points ? wdist[r] / row.pred_points : 0;
    row.leg_blend = row.pred_points ? blend[r] / row.pred_points : 0;
  }
  return out;
}

}  // namespace skirt::model
