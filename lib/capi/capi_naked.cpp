// capi_naked.cpp: the posed naked body as a prediction on a dataset split: the yardstick a clothed
// avatar (trained or fitted) has to beat on held-out poses.
#include "body/mesh_normals.hpp"
#include "body/posing.hpp"
#include "capi_internal.hpp"
#include "geometry/metrics.hpp"
#include "geometry/point_batch.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

extern "C" {

SKIRT_API skirt_status skirt_body_evaluate(skirt_context* ctx, const skirt_body* body, const skirt_dataset* ds,
                                           skirt_split split, skirt_metrics* out) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(ds, "dataset");
    need(out, "out");
    check_struct(out->struct_size, sizeof(skirt_metrics), "skirt_metrics");
    const auto& cap = ds->split(checked_split(split));
    if (cap.frames.empty()) skirt::fail(ErrorCode::kInvalidSize, "the dataset split has no frames");
    const skirt::body::BodyModel& m = body ? body->model : ds->body;
    auto& rt = *ctx->rt;
    skirt::body::BodyPoser poser(rt, m);
    double cd = 0, s2m = 0, m2s = 0, nml = 0;
    for (const auto& f : cap.frames) {
      if (f.pose.size() != size_t(m.num_joints) * 3)
        skirt::fail(ErrorCode::kInvalidArgument, "frame '" + f.name + "': its pose is not of this body (" +
                                                     std::to_string(m.num_joints) + " joints)");
      skirt::body::PoseBatch pb;
      pb.frames = 1;
      pb.poses = f.pose;
      pb.trans = f.trans;
      pb.betas = cap.betas;
      const auto posed = poser.pose_to_host(pb);
      std::vector<float> vn;
      skirt::body::compute_vertex_normals(posed.vertices, m.faces, vn);
      using namespace skirt::geometry;
      const PointBatch pred = PointBatch::upload(rt, {posed.vertices});
      const PointBatch scan = PointBatch::upload(rt, {f.scan_points});
      const Metrics r = evaluate_metrics(rt, pred, upload_field(rt, pred, {vn}, 3), scan,
                                         upload_field(rt, scan, {f.scan_normals}, 3));
      cd += r.cd, s2m += r.s2m, m2s += r.m2s, nml += r.nml;
    }
    const double n = double(cap.frames.size());
    out->cd = cd / n, out->s2m = s2m / n, out->m2s = m2s / n, out->nml = nml / n;
    out->radius_mean = out->radius_std = 0;
    out->frames = static_cast<int32_t>(cap.frames.size());
  });
}

}  // extern "C"
