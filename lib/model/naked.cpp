// naked.cpp: every frame posed in one batch, the metrics of all frames in one evaluation.
#include "model/naked.hpp"

#include "base/error.hpp"
#include "body/posing.hpp"
#include "geometry/point_batch.hpp"

namespace skirt::model {

EvalResult evaluate_naked_body(Runtime& rt, const body::BodyModel& body, const std::vector<CaptureFrame>& frames,
                               const std::vector<float>& betas) {
  require(!frames.empty(), ErrorCode::kInvalidSize, "evaluate_naked_body: no frames");
  const size_t J3 = size_t(body.num_joints) * 3;
  body::PoseBatch pb;
  pb.frames = static_cast<int>(frames.size());
  pb.betas = betas;
  for (const auto& f : frames) {
    if (f.pose.size() != J3)
      fail(ErrorCode::kInvalidArgument,
           "frame '" + f.name + "': its pose is not of this body (" + std::to_string(body.num_joints) + " joints)");
    pb.poses.insert(pb.poses.end(), f.pose.begin(), f.pose.end());
    if (f.trans.size() == 3)
      pb.trans.insert(pb.trans.end(), f.trans.begin(), f.trans.end());
    else
      pb.trans.insert(pb.trans.end(), 3, 0.f);
  }
  body::BodyPoser poser(rt, body);
  const body::PosedMeshes posed = poser.pose_to_host(pb);
  const size_t V3 = size_t(posed.num_vertices) * 3;
  std::vector<std::vector<float>> pv, pn, sv, sn;
  for (size_t i = 0; i < frames.size(); ++i) {
    pv.emplace_back(posed.vertices.begin() + i * V3, posed.vertices.begin() + (i + 1) * V3);
    pn.emplace_back(posed.normals.begin() + i * V3, posed.normals.begin() + (i + 1) * V3);
    sv.push_back(frames[i].scan_points);
    sn.push_back(frames[i].scan_normals);
  }
  using namespace geometry;
  const PointBatch pred = PointBatch::upload(rt, pv), scan = PointBatch::upload(rt, sv);
  EvalResult r;
  r.metrics = evaluate_metrics(rt, pred, upload_field(rt, pred, pn, 3), scan, upload_field(rt, scan, sn, 3));
  return r;
}

}  // namespace skirt::model
