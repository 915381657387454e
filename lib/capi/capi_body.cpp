// capi_body.cpp: body models through the C API: procedural, SMPL-family .npz, posing, posmaps.
#include <cmath>
#include <cstring>

#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "body/posing.hpp"
#include "body/posmap.hpp"
#include "body/procedural_body.hpp"
#include "body/smpl_loader.hpp"
#include "capi_internal.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

extern "C" {

SKIRT_API void skirt_procedural_options_init(skirt_procedural_options* o) {
  if (!zero_init(o)) return;
  o->height = 1.70f, o->girth = 1.f, o->hips = 1.f, o->target_vertices = 7000;
}

SKIRT_API skirt_status skirt_body_create_procedural(const skirt_procedural_options* o, skirt_body** out) {
  return guard(nullptr, [&] {
    need(out, "out");
    *out = nullptr;
    skirt::body::ProceduralBodyParams p;
    if (o) {
      check_struct(o->struct_size, sizeof(skirt_procedural_options), "skirt_procedural_options");
      p.height = o->height, p.girth = o->girth, p.hips = o->hips, p.target_vertices = o->target_vertices;
    }
    auto b = std::make_unique<skirt_body>();
    b->model = skirt::body::make_procedural_body(p);
    b->spec = {{"kind", "procedural"},
               {"height", p.height},
               {"girth", p.girth},
               {"hips", p.hips},
               {"target_vertices", p.target_vertices}};
    *out = b.release();
  });
}

SKIRT_API skirt_status skirt_body_load_npz(const char* path, skirt_body** out) {
  return guard(nullptr, [&] {
    need(out, "out");
    *out = nullptr;
    need(path, "path");
    auto b = std::make_unique<skirt_body>();
    b->model = skirt::body::load_smpl_npz(path);
    const auto bytes = skirt::read_file(path);
    skirt::Sha256 h;
    h.update(bytes.data(), bytes.size());
    b->spec = {{"kind", "npz"}, {"path", path}, {"sha256", h.hex()}};
    *out = b.release();
  });
}

SKIRT_API void skirt_body_destroy(skirt_body* body) { delete body; }

SKIRT_API skirt_status skirt_body_info(const skirt_body* body, int32_t* nv, int32_t* nj, int32_t* nf) {
  return guard(nullptr, [&] {
    need_body(body);
    if (nv) *nv = body->model.num_vertices;
    if (nj) *nj = body->model.num_joints;
    if (nf) *nf = body->model.num_faces();
  });
}

SKIRT_API skirt_status skirt_body_pose(skirt_context* ctx, const skirt_body* body, const float* poses,
                                       const float* trans, int32_t frames, float* vertices, size_t capacity) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need_body(body);
    need(poses, "poses");
    need(vertices, "vertices");
    if (frames <= 0) skirt::fail(ErrorCode::kInvalidSize, "frames must be > 0");
    const auto& m = body->model;
    need_capacity(capacity, size_t(frames) * m.num_vertices * 3, "skirt_body_pose: vertices buffer holds");
    const skirt::body::PoseBatch pb = checked_pose_batch(poses, trans, frames, m.num_joints);
    skirt::body::BodyPoser poser(*ctx->rt, m);
    const auto out = poser.pose_to_host(pb);
    std::memcpy(vertices, out.vertices.data(), out.vertices.size() * sizeof(float));
  });
}

SKIRT_API skirt_status skirt_body_posmap(skirt_context* ctx, const skirt_body* body, const float* pose,
                                         const float* trans, int32_t resolution, float* out, size_t capacity) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need_body(body);
    need(pose, "pose");
    need(out, "out");
    if (resolution < 8 || resolution > 2048)
      skirt::fail(ErrorCode::kInvalidArgument, "resolution must be in [8, 2048]");
    need_capacity(capacity, size_t(resolution) * resolution * 3, "skirt_body_posmap: out buffer holds");
    const auto& m = body->model;
    const skirt::body::PoseBatch pb = checked_pose_batch(pose, trans, 1, m.num_joints, "pose");
    const auto posed = skirt::body::pose_cpu(m, pb);
    const auto raster = skirt::body::rasterize_uv_cpu(m, resolution);
    const auto pm = skirt::body::posmap_cpu(m, raster, posed.vertices.data());
    std::memcpy(out, pm.data(), pm.size() * sizeof(float));
  });
}

}  // extern "C"
