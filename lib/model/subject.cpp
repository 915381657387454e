// subject.cpp: query-set constants of a body and the device frame store.
#include "model/subject.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "base/rng.hpp"
#include "body/mesh_normals.hpp"
#include "body/posing.hpp"
#include "geometry/point_batch.hpp"
#include "model/regions.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

namespace {

// Interleaved [Q][C] -> channel-first [C][Q].
std::vector<float> channel_first(const std::vector<float>& v, int Q, int C) {
  std::vector<float> out(static_cast<size_t>(Q) * C);
  for (int i = 0; i < Q; ++i)
    for (int c = 0; c < C; ++c) out[static_cast<size_t>(c) * Q + i] = v[static_cast<size_t>(i) * C + c];
  return out;
}

// w = g w_body + (1 - g) w per query ([J][Q] weights, g [Q]).
void blend_towards(int J, int Q, const float* g, const float* w_body, float* w) {
  for (int i = 0; i < Q; ++i) {
    if (g[i] == 0.f) continue;
    for (int j = 0; j < J; ++j) {
      float& v = w[static_cast<size_t>(j) * Q + i];
      v = static_cast<float>(double(g[i]) * w_body[static_cast<size_t>(j) * Q + i] + (1.0 - g[i]) * v);
    }
  }
}

// QueryData::on_leg as floats, the mask kernels read.
std::vector<float> leg_mask(const std::vector<unsigned char>& on_leg) { return {on_leg.begin(), on_leg.end()}; }

}  // namespace

void copy_device(Runtime& rt, cl_mem src, size_t src_off, cl_mem dst, size_t dst_off, size_t bytes) {
  if (bytes == 0) return;
  cl_check(clEnqueueCopyBuffer(rt.queue(), src, dst, src_off, dst_off, bytes, 0, nullptr, nullptr),
           "clEnqueueCopyBuffer");
}

Subject::Subject(Runtime& rt, const body::BodyModel& body, const std::vector<float>& betas, const ModelConfig& cfg)
    : body_(body), betas_(betas) {
  require(!body_.uvs.empty() && !body_.uv_faces.empty(), ErrorCode::kInvalidArgument,
          "the body model has no UV atlas (vt/ft): SkiRT's queries and posmaps need one");
  build_queries(rt, cfg.coarse.query_res, coarse_);
  if (cfg.fine.query_res == cfg.coarse.query_res) {
    fine_.set = coarse_.set;
    fine_.Q = coarse_.Q;
    fine_.tpos = coarse_.tpos, fine_.tnrm = coarse_.tnrm, fine_.bhat = coarse_.bhat;
    fine_.w_body = coarse_.w_body, fine_.uv = coarse_.uv, fine_.on_leg = coarse_.on_leg;
    fine_.region = coarse_.region;
    fine_.leg_vertices[0] = coarse_.leg_vertices[0], fine_.leg_vertices[1] = coarse_.leg_vertices[1];
    fine_.d_tpos = Buffer::from(rt, fine_.tpos), fine_.d_tnrm = Buffer::from(rt, fine_.tnrm);
    fine_.d_bhat = Buffer::from(rt, fine_.bhat), fine_.d_w_body = Buffer::from(rt, fine_.w_body);
    fine_.d_uv = Buffer::from(rt, fine_.uv), fine_.d_on_leg = Buffer::from(rt, leg_mask(fine_.on_leg));
  } else {
    build_queries(rt, cfg.fine.query_res, fine_);
  }
  posmap_raster_ = body::rasterize_uv_device(rt, body_, cfg.fine.posmap_res);
}

void Subject::build_queries(Runtime& rt, int res, QueryData& q) {
  const body::QuerySet set = body::make_query_set(body::rasterize_uv_device(rt, body_, res));
  require(set.size() >= 16, ErrorCode::kInvalidArgument,
          "the body's UV atlas covers only " + std::to_string(set.size()) + " pixels at " + std::to_string(res) + "^2");
  build_query_data(rt, set, q);
}

void Subject::build_query_data(Runtime& rt, const body::QuerySet& set, QueryData& q) {
  require(set.size() >= 1, ErrorCode::kInvalidSize, "an empty query set");
  q.set = set;
  q.Q = q.set.size();
  const int V = body_.num_vertices, J = body_.num_joints;
  std::vector<float> tn;
  body::compute_vertex_normals(body_.vertices, body_.faces, tn);
  const auto shaped = body::shaped_vertices(body_, betas_);
  q.tpos = channel_first(
      body::interpolate_cpu(body_.faces, body_.vertices.data(), V, 3, 1, q.set.face, q.set.bary, false), q.Q, 3);
  q.tnrm = channel_first(body::interpolate_cpu(body_.faces, tn.data(), V, 3, 1, q.set.face, q.set.bary, true), q.Q, 3);
  q.bhat =
      channel_first(body::interpolate_cpu(body_.faces, shaped.data(), V, 3, 1, q.set.face, q.set.bary, false), q.Q, 3);
  q.w_body = channel_first(
      body::interpolate_cpu(body_.faces, body_.weights.data(), V, J, 1, q.set.face, q.set.bary, false), q.Q, J);
  q.uv = channel_first(q.set.uv_grid, q.Q, 2);
  q.on_leg.assign(q.Q, 0);
  const bool named = body_.joint_names.size() == static_cast<size_t>(J);
  // A body without joint names has no regions: every query counts as torso and none as a leg, so the
  // torso-only switches (fine.base_near_torso, loss.rgl_off_legs_torso) then reach every query.
  q.region.assign(q.Q, static_cast<unsigned char>(Region::kTorso));
  for (int i = 0; named && i < q.Q; ++i) {
    const std::string& joint = body_.joint_names[dominant_joint(&q.w_body[i], J, q.Q)];
    q.on_leg[i] = leg_side(joint) != 0;
    q.region[i] = static_cast<unsigned char>(region_of_joint(joint));
  }
  for (auto& l : q.leg_vertices) l.clear();
  for (int v = 0; named && v < V; ++v) {
    const int side = leg_side(body_.joint_names[dominant_joint(&body_.weights[static_cast<size_t>(v) * J], J)]);
    if (side != 0)
      q.leg_vertices[side > 0 ? 0 : 1].insert(q.leg_vertices[side > 0 ? 0 : 1].end(), &shaped[3 * size_t(v)],
                                              &shaped[3 * size_t(v)] + 3);
  }
  q.d_tpos = Buffer::from(rt, q.tpos), q.d_tnrm = Buffer::from(rt, q.tnrm), q.d_bhat = Buffer::from(rt, q.bhat);
  q.d_w_body = Buffer::from(rt, q.w_body), q.d_uv = Buffer::from(rt, q.uv);
  q.d_on_leg = Buffer::from(rt, leg_mask(q.on_leg));
}

field::LbsField build_field(Runtime& rt, const body::BodyModel& body, const ModelConfig& cfg) {
  field::FieldConfig fc;
  fc.grid.lo = {-cfg.field.xy_extent, -cfg.field.xy_extent, -cfg.field.z_extent};
  fc.grid.hi = {cfg.field.xy_extent, cfg.field.xy_extent, cfg.field.z_extent};
  fc.grid.n = {cfg.field.res_xy, cfg.field.res_xy, cfg.field.res_z};
  if (cfg.field.blend > 0) {
    // smoother.hpp: the blending length is L = h sqrt(1.008 (1 - beta) / beta), so beta follows from L in
    // metres and the grid's spacing h (the finest axis).
    const float h = std::min({fc.grid.spacing(0), fc.grid.spacing(1), fc.grid.spacing(2)});
    const float L = cfg.field.blend, a = 1.008f * h * h;
    fc.smoother.fidelity = std::min(0.999f, a / (L * L + a));
  }
  fc.smoother.anchor_distance = cfg.field.anchor;
  return field::LbsField::build(rt, body, fc);
}

std::vector<float> body_near_share(float d, int Q, const float* base, const float* bhat, const float* keep) {
  std::vector<float> g(static_cast<size_t>(Q));
  for (int i = 0; i < Q; ++i) {
    double o2 = 0;
    for (int c = 0; c < 3; ++c) o2 += std::pow(double(base[c * Q + i]) - bhat[c * Q + i], 2);
    g[i] = static_cast<float>(near_gate(std::sqrt(o2), d) * (keep ? keep[i] : 1.0));
  }
  return g;
}

void body_near_blend(float d, int J, int Q, const float* base, const float* bhat, const float* w_body, float* w,
                     const float* keep) {
  blend_towards(J, Q, body_near_share(d, Q, base, bhat, keep).data(), w_body, w);
}

std::vector<float> leg_clarity(int Q, const float* base, const unsigned char* on_leg,
                               const std::vector<float> (&leg_vertices)[2]) {
  std::vector<float> keep(static_cast<size_t>(Q), 1.f);
  if (leg_vertices[0].empty() || leg_vertices[1].empty()) return keep;
#pragma omp parallel for schedule(static)
  for (int i = 0; i < Q; ++i) {
    if (!on_leg[i]) continue;
    double d2[2] = {1e300, 1e300};
    for (int s = 0; s < 2; ++s) {
      const std::vector<float>& v = leg_vertices[s];
      for (size_t k = 0; k < v.size(); k += 3) {
        const double dx = base[i] - v[k], dy = base[Q + i] - v[k + 1], dz = base[2 * Q + i] - v[k + 2];
        d2[s] = std::min(d2[s], dx * dx + dy * dy + dz * dz);
      }
    }
    const double r = std::sqrt(std::min(d2[0], d2[1]) / std::max(std::max(d2[0], d2[1]), 1e-30));
    keep[i] = static_cast<float>(std::clamp((kLegAmbiguous - r) / (kLegAmbiguous - kLegClear), 0.0, 1.0));
  }
  return keep;
}

namespace {
bool uses_body_near(const ModelConfig& cfg) { return cfg.field.body_near > 0.f && cfg.needs_coarse(); }

// The share of the body's weights field.body_near gives each base point ([3][Q] on device), under
// field.body_near_legs' keep: one host read, since it runs once per outfit and query set. Empty without
// body_near. query_field's blend and lbs_freedom's freedom both come from here, so they cannot disagree.
std::vector<float> body_share(Runtime& rt, const ModelConfig& cfg, const QueryData& q, const Buffer& base) {
  if (!uses_body_near(cfg)) return {};
  std::vector<float> hb(3 * static_cast<size_t>(q.Q)), keep;
  base.read(rt, hb.data(), hb.size() * sizeof(float));
  if (cfg.field.body_near_legs == 0) {  // the legs keep the field's weights
    keep.assign(static_cast<size_t>(q.Q), 1.f);
    for (int i = 0; i < q.Q; ++i) keep[i] = q.on_leg[i] ? 0.f : 1.f;
  } else if (cfg.field.body_near_legs == 2) {  // only where the point is clearly one leg's
    keep = leg_clarity(q.Q, hb.data(), q.on_leg.data(), q.leg_vertices);
  }
  return body_near_share(cfg.field.body_near, q.Q, hb.data(), q.bhat.data(), keep.empty() ? nullptr : keep.data());
}

// m = 1 - share ([Q], 1 everywhere where share is empty) into a device buffer.
void write_freedom(Runtime& rt, int Q, const std::vector<float>& share, Buffer& m) {
  std::vector<float> hm(static_cast<size_t>(Q), 1.f);
  for (size_t i = 0; i < share.size(); ++i) hm[i] = 1.f - share[i];
  if (m.bytes() != hm.size() * sizeof(float)) m = Buffer(rt, hm.size() * sizeof(float));
  m.write(rt, hm.data(), hm.size() * sizeof(float));
}
}  // namespace

void query_field(Runtime& rt, const field::LbsField& fld, const ModelConfig& cfg, const QueryData& q,
                 const Buffer& base, Buffer& w, Buffer* freedom) {
  const int J = fld.num_joints();
  if (w.bytes() != static_cast<size_t>(J) * q.Q * sizeof(float))
    w = Buffer(rt, static_cast<size_t>(J) * q.Q * sizeof(float));
  fld.query(rt, base.mem(), q.Q, q.Q, w.mem());
  const std::vector<float> share = body_share(rt, cfg, q, base);
  if (freedom) write_freedom(rt, q.Q, share, *freedom);
  if (share.empty()) return;
  std::vector<float> hw(static_cast<size_t>(J) * q.Q);
  w.read(rt, hw.data(), hw.size() * sizeof(float));
  blend_towards(J, q.Q, share.data(), q.w_body.data(), hw.data());
  w.write(rt, hw.data(), hw.size() * sizeof(float));
}

void lbs_freedom(Runtime& rt, const ModelConfig& cfg, const QueryData& q, const Buffer& base, Buffer& m) {
  write_freedom(rt, q.Q, body_share(rt, cfg, q, base), m);
}

bool has_pose_blend_shapes(const body::BodyModel& body) { return body.num_pose_basis > 0 && !body.posedirs.empty(); }

PosedFrames pose_frames(Runtime& rt, const Subject& s, const std::vector<float>& poses, const std::vector<float>& trans,
                        int F, bool with_coarse, bool with_bhat) {
  const auto& body = s.body();
  const int J = body.num_joints, V = body.num_vertices;
  body::PoseBatch batch;
  batch.frames = F;
  batch.poses = poses;
  batch.trans = trans;
  batch.betas = s.betas();
  body::BodyPoser poser(rt, body);
  // Without pose blend shapes every frame's b-hat is the shaped body (QueryData::bhat): nothing to store.
  const bool frame_bhat = with_bhat && has_pose_blend_shapes(body);
  Buffer verts, normals, rest;
  const auto jt = poser.pose(batch, verts, normals, frame_bhat ? &rest : nullptr);  // validates sizes and NaN/Inf
  PosedFrames out;
  out.frames = F;
  std::vector<float> a34(static_cast<size_t>(F) * J * kAffineFloats);  // the 4x4 matrices' top rows
  for (size_t i = 0; i < static_cast<size_t>(F) * J; ++i)
    std::copy_n(&jt.A[i * 16], kAffineFloats, &a34[i * kAffineFloats]);
  out.A = Buffer::from(rt, a34);
  const size_t vstride = static_cast<size_t>(V) * 3;
  auto at_queries = [&](const QueryData& q, Buffer& dst, Buffer* dst_bhat) {
    body::BaryInterpolator interp = body::BaryInterpolator::for_queries(rt, body, q.set);
    interp.interpolate(verts, 3, F, vstride, dst, false, 3 * static_cast<size_t>(q.Q), 1, q.Q);
    if (dst_bhat) interp.interpolate(rest, 3, F, vstride, *dst_bhat, false, 3 * static_cast<size_t>(q.Q), 1, q.Q);
  };
  at_queries(s.fine(), out.b_fine, frame_bhat ? &out.bhat_fine : nullptr);
  if (with_coarse) at_queries(s.coarse(), out.b_coarse, frame_bhat ? &out.bhat_coarse : nullptr);
  const size_t RR = static_cast<size_t>(s.posmap_res()) * s.posmap_res();
  body::BaryInterpolator pm = body::BaryInterpolator::for_posmap(rt, body, s.posmap_raster());
  pm.interpolate(verts, 3, F, vstride, out.posmaps, false, 3 * RR, 1, RR);
  return out;
}

FrameStore make_frame_store(Runtime& rt, const Subject& s, const std::vector<CaptureFrame>& frames, int scan_points,
                            uint32_t seed, bool with_coarse, bool with_bhat) {
  const int F = static_cast<int>(frames.size());
  require(F > 0, ErrorCode::kInvalidSize, "no frames to prepare");
  const int J = s.joints();
  std::vector<float> poses, trans;
  poses.reserve(static_cast<size_t>(F) * J * 3);
  for (const auto& f : frames) {
    poses.insert(poses.end(), f.pose.begin(), f.pose.end());
    if (f.trans.empty())
      trans.insert(trans.end(), {0.f, 0.f, 0.f});
    else
      trans.insert(trans.end(), f.trans.begin(), f.trans.end());
  }
  FrameStore st;
  st.posed = pose_frames(rt, s, poses, trans, F, with_coarse, with_bhat);
  int maxn = 0;
  for (const auto& f : frames) maxn = std::max(maxn, std::min(scan_points, static_cast<int>(f.scan_points.size() / 3)));
  st.spad = static_cast<int>(round_up(static_cast<size_t>(maxn), geometry::kPointPad));
  std::vector<float> sp(static_cast<size_t>(F) * 3 * st.spad, 0.f), sn(sp.size(), 0.f);
  for (int fi = 0; fi < F; ++fi) {
    const auto& f = frames[fi];
    const int n = static_cast<int>(f.scan_points.size() / 3);
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    if (n > scan_points) {  // deterministic subsample: a seeded shuffle, first scan_points kept
      Rng(uint64_t(seed) * 7919u + static_cast<uint32_t>(fi)).shuffle(order);
      order.resize(scan_points);
      std::sort(order.begin(), order.end());
    }
    const int m = static_cast<int>(order.size());
    st.counts.push_back(m);
    st.names.push_back(f.name);
    for (int i = 0; i < m; ++i)
      for (int c = 0; c < 3; ++c) {
        const size_t o = (static_cast<size_t>(fi) * 3 + c) * st.spad + i;
        sp[o] = f.scan_points[static_cast<size_t>(order[i]) * 3 + c];
        sn[o] = f.scan_normals[static_cast<size_t>(order[i]) * 3 + c];
      }
  }
  st.scans = Buffer::from(rt, sp);
  st.scan_normals = Buffer::from(rt, sn);
  return st;
}

}  // namespace skirt::model
