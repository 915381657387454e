// capi_avatar.cpp: training, avatar files, animation (host buffers or the caller's cl_mem) and
// evaluation through the C API.
#include <cstdio>
#include <cstring>
#include <functional>

#include "capi_internal.hpp"
#include "geometry/metrics.hpp"
#include "io/json_config.hpp"
#include "model/trainer.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

namespace {

skirt::model::ModelConfig config_from(const skirt_train_options* o) {
  std::string preset = "quick", method = "skirt";
  nlohmann::json overrides = nlohmann::json::object();
  if (o) {
    check_struct(o->struct_size, sizeof(skirt_train_options), "skirt_train_options");
    if (o->preset) preset = o->preset;
    if (o->method) method = o->method;
    if (o->overrides_json && *o->overrides_json) {
      // Syntax errors and numbers out of range (1e999) are the caller's: kInvalidArgument with the position.
      overrides = skirt::io::parse_json(o->overrides_json, "overrides_json", ErrorCode::kInvalidArgument);
      if (!overrides.is_object()) skirt::fail(ErrorCode::kInvalidArgument, "overrides_json is not a JSON object");
    }
  }
  return skirt::model::make_config(preset, method, overrides, "overrides_json");
}

// The caller's poses (frames*J*3 for the animating body) and optional translations as vectors; call
// after animator_for (which builds the avatar's own body when body is NULL).
void copy_poses(const skirt_avatar* a, const skirt_body* body, const float* poses, const float* trans, int32_t frames,
                std::vector<float>& p, std::vector<float>& t) {
  const size_t J = body ? body->model.num_joints : a->own_body->num_joints;
  skirt::body::PoseBatch pb = checked_pose_batch(poses, trans, frames, J);
  p = std::move(pb.poses);
  t = std::move(pb.trans);
}

// An evaluation's figures into the caller's skirt_metrics.
// NULL gives the defaults; out-of-range values are refused (kInvalidArgument).
skirt::model::UpsampleOptions upsample_from(const skirt_upsample_options* o) {
  skirt::model::UpsampleOptions u;
  if (o) {
    check_struct(o->struct_size, sizeof(skirt_upsample_options), "skirt_upsample_options");
    u.loops = o->loops;
    u.samples = o->samples;
    u.seed = o->seed;
  }
  skirt::model::validate(u);
  return u;
}

}  // namespace

namespace skirt::capi {
skirt::model::ModelConfig train_config_from(const skirt_train_options* o) { return config_from(o); }

skirt::model::TrainOptions train_options_from(const skirt_train_options* o) {
  skirt::model::TrainOptions to;
  if (o && o->checkpoint_dir) to.checkpoint_dir = o->checkpoint_dir;
  to.resume = !o || o->resume != 0;
  if (o && o->progress) {
    auto fn = o->progress;
    void* user = o->user;
    to.progress = [fn, user](const skirt::model::TrainProgress& p) {
      // The fraction is the job's time share (one estimate over all stages), so no ETA in the message.
      char msg[256];
      if (p.stage == "field")
        std::snprintf(msg, sizeof msg, "%s", p.step == 0 ? "building the LBS field" : "LBS field ready");
      else
        std::snprintf(msg, sizeof msg, "epoch %d/%d step %d/%d loss %.4g", p.epoch + 1, p.epochs, p.step + 1, p.steps,
                      p.loss);
      return fn(p.stage.c_str(), p.fraction, msg, user) == 0;
    };
  }
  return to;
}

skirt::model::Animator& animator_for(skirt_context* ctx, skirt_avatar* a, const skirt_body* body) {
  const skirt::body::BodyModel* model = nullptr;
  if (body) {
    model = &body->model;
  } else {
    if (!a->own_body)
      a->own_body = std::make_unique<skirt::body::BodyModel>(skirt::model::body_from_spec(a->avatar.body_spec));
    model = a->own_body.get();
  }
  const uint64_t key = body ? body->serial : 0;
  if (!a->animator || a->animator_ctx != ctx->serial || a->animator_body != key) {
    a->animator.reset();
    a->animator = std::make_unique<skirt::model::Animator>(*ctx->rt, a->avatar, *model, 4);
    a->animator_ctx = ctx->serial;
    a->animator_body = key;
  }
  return *a->animator;
}
}  // namespace skirt::capi

namespace {
// The checks every animate entry point shares.
void check_animate_args(const skirt_context* ctx, const skirt_avatar* a, const float* poses, const void* points,
                        const void* normals, int32_t frames, const char* points_name, const char* normals_name) {
  need_ctx(ctx);
  need_avatar(a);
  need(poses, "poses");
  need(points, points_name);
  need(normals, normals_name);
  if (frames <= 0) skirt::fail(ErrorCode::kInvalidSize, "frames must be > 0");
}

// skirt_avatar_evaluate(_upsampled, _ex): the metrics of a split, of upsampled clouds when u is not
// null; fn (may be null) gets the progress and may cancel.
void evaluate_split(skirt_context* ctx, skirt_avatar* a, const skirt_body* body, const skirt_dataset* ds,
                    const skirt_split& split, const skirt::model::UpsampleOptions* u, skirt_metrics* out,
                    skirt_progress_fn fn = nullptr, void* user = nullptr) {
  need_ctx(ctx);
  need_avatar(a);
  need(ds, "dataset");
  need(out, "out");
  check_struct(out->struct_size, sizeof(skirt_metrics), "skirt_metrics");
  const auto& cap = ds->split(checked_split(split));
  if (cap.frames.empty()) skirt::fail(ErrorCode::kInvalidSize, "the dataset split has no frames");
  auto& an = animator_for(ctx, a, body);
  std::function<bool(int, int)> progress;
  if (fn)
    progress = [fn, user](int done, int total) {
      char msg[64];
      std::snprintf(msg, sizeof msg, "frames %d/%d", done, total);
      return fn("evaluate", double(done) / total, msg, user) == 0;
    };
  const auto r = an.evaluate(cap.frames, 1 << 30, nullptr, nullptr, u, progress);
  fill_metrics(r, static_cast<int32_t>(cap.frames.size()), out);
}
}  // namespace

extern "C" {

SKIRT_API void skirt_train_options_init(skirt_train_options* o) {
  if (!zero_init(o)) return;
  o->resume = 1;
}

SKIRT_API skirt_status skirt_config_json(const skirt_train_options* o, char* buf, size_t capacity, size_t* needed) {
  return guard(nullptr, [&] { copy_out(skirt::model::to_json(config_from(o)).dump(2), buf, capacity, needed); });
}

SKIRT_API skirt_status skirt_train(skirt_context* ctx, const skirt_dataset* ds, const skirt_train_options* o,
                                   skirt_avatar** out) {
  return skirt_train_outfits(ctx, &ds, nullptr, 1, o, out);
}

SKIRT_API skirt_status skirt_avatar_save(const skirt_avatar* a, const char* path) {
  return guard(nullptr, [&] {
    need_avatar(a);
    need(path, "path");
    a->avatar.save(path);
  });
}

SKIRT_API skirt_status skirt_avatar_load(const char* path, skirt_avatar** out) {
  return guard(nullptr, [&] {
    need(out, "out");
    *out = nullptr;
    need(path, "path");
    auto a = std::make_unique<skirt_avatar>();
    a->avatar = skirt::model::Avatar::load(path);
    *out = a.release();
  });
}

SKIRT_API void skirt_avatar_destroy(skirt_avatar* a) { delete a; }

SKIRT_API skirt_status skirt_avatar_body(const skirt_avatar* a, skirt_body** out) {
  return guard(nullptr, [&] {
    if (out) *out = nullptr;  // cleared on every failure, a NULL avatar included
    need_avatar(a);
    need(out, "out");
    auto b = std::make_unique<skirt_body>();
    b->model = skirt::model::body_from_spec(a->avatar.body_spec);
    b->spec = a->avatar.body_spec;
    *out = b.release();
  });
}

SKIRT_API skirt_status skirt_avatar_num_points(const skirt_avatar* a, int32_t* count) {
  return guard(nullptr, [&] {
    need_avatar(a);
    need(count, "count");
    *count = a->avatar.num_points();
  });
}

SKIRT_API skirt_status skirt_avatar_animate(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                            const float* poses, const float* trans, int32_t frames, float* points,
                                            float* normals, size_t capacity) {
  return guard(ctx, [&] {
    check_animate_args(ctx, a, poses, points, normals, frames, "points", "normals");
    const size_t floats = size_t(frames) * a->avatar.num_points() * 3;
    need_capacity(capacity, floats, "skirt_avatar_animate: buffers hold");
    auto& an = animator_for(ctx, a, body);
    std::vector<float> p, t;
    copy_poses(a, body, poses, trans, frames, p, t);
    std::vector<float> xs, ns;
    an.animate(p, t, frames, xs, ns);
    std::memcpy(points, xs.data(), floats * sizeof(float));
    std::memcpy(normals, ns.data(), floats * sizeof(float));
  });
}

SKIRT_API skirt_status skirt_avatar_animate_cl(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                               const float* poses, const float* trans, int32_t frames, void* cl_points,
                                               void* cl_normals) {
  return guard(ctx, [&] {
    check_animate_args(ctx, a, poses, cl_points, cl_normals, frames, "cl_points", "cl_normals");
    const size_t bytes = size_t(frames) * a->avatar.num_points() * 3 * sizeof(float);
    for (void* m : {cl_points, cl_normals}) {
      size_t size = 0;
      cl_context c = nullptr;
      skirt::cl_check(clGetMemObjectInfo(static_cast<cl_mem>(m), CL_MEM_SIZE, sizeof(size), &size, nullptr),
                      "clGetMemObjectInfo");
      skirt::cl_check(clGetMemObjectInfo(static_cast<cl_mem>(m), CL_MEM_CONTEXT, sizeof(c), &c, nullptr),
                      "clGetMemObjectInfo");
      if (c != ctx->rt->context())
        skirt::fail(ErrorCode::kInvalidArgument, "the cl_mem buffers must belong to the context's cl_context");
      if (size < bytes)
        skirt::fail(ErrorCode::kInvalidSize,
                    "cl_mem buffer of " + std::to_string(size) + " bytes, the call writes " + std::to_string(bytes));
    }
    auto& an = animator_for(ctx, a, body);
    std::vector<float> p, t;
    copy_poses(a, body, poses, trans, frames, p, t);
    an.animate_device(p, t, frames, static_cast<cl_mem>(cl_points), static_cast<cl_mem>(cl_normals));
  });
}

SKIRT_API void skirt_metrics_init(skirt_metrics* m) {
  if (!zero_init(m)) return;
}

SKIRT_API skirt_status skirt_metrics_compute(skirt_context* ctx, const float* pp, const float* pn, size_t np,
                                             const float* sp, const float* sn, size_t ns, skirt_metrics* out) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need(pp, "pred_points");
    need(pn, "pred_normals");
    need(sp, "scan_points");
    need(sn, "scan_normals");
    need(out, "out");
    check_struct(out->struct_size, sizeof(skirt_metrics), "skirt_metrics");
    if (np == 0 || ns == 0) skirt::fail(ErrorCode::kInvalidSize, "metrics need at least one point on each side");
    need_count(np, "pred_count");
    need_count(ns, "scan_count");
    need_finite(pp, 3 * np, "pred_points");
    need_finite(pn, 3 * np, "pred_normals");
    need_finite(sp, 3 * ns, "scan_points");
    need_finite(sn, 3 * ns, "scan_normals");
    auto& rt = *ctx->rt;
    using namespace skirt::geometry;
    const PointBatch pred = PointBatch::upload(rt, {std::vector<float>(pp, pp + 3 * np)});
    const PointBatch scan = PointBatch::upload(rt, {std::vector<float>(sp, sp + 3 * ns)});
    const auto pnb = upload_field(rt, pred, {std::vector<float>(pn, pn + 3 * np)}, 3);
    const auto snb = upload_field(rt, scan, {std::vector<float>(sn, sn + 3 * ns)}, 3);
    const Metrics m = evaluate_metrics(rt, pred, pnb, scan, snb);
    out->cd = m.cd, out->s2m = m.s2m, out->m2s = m.m2s, out->nml = m.nml, out->frames = 1;
    out->radius_mean = out->radius_std = 0;
    if (np >= static_cast<size_t>(PointGrid::kRadiusK)) {  // knn_radius needs k points
      PointGrid g;
      skirt::Buffer radius;
      RadiusStats radii;
      g.build(rt, pred);
      g.add_radius_stats(rt, pred, 1, radius, radii);
      out->radius_mean = radii.mean();
      out->radius_std = radii.std();
    }
  });
}

SKIRT_API skirt_status skirt_avatar_evaluate(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                             const skirt_dataset* ds, skirt_split split, skirt_metrics* out) {
  return guard(ctx, [&] { evaluate_split(ctx, a, body, ds, split, nullptr, out); });
}

SKIRT_API void skirt_upsample_options_init(skirt_upsample_options* o) {
  if (!zero_init(o)) return;
  const skirt::model::UpsampleOptions d;
  o->loops = d.loops;
  o->samples = d.samples;
  o->seed = d.seed;
}

SKIRT_API skirt_status skirt_avatar_upsampled_max_points(const skirt_avatar* a, const skirt_upsample_options* o,
                                                         int32_t* count) {
  return guard(nullptr, [&] {
    need_avatar(a);
    need(count, "count");
    const auto u = upsample_from(o);
    *count = skirt::model::upsampled_max_points(a->avatar.num_points(), u);
  });
}

SKIRT_API skirt_status skirt_avatar_animate_upsampled(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                                      const float* poses, const float* trans, int32_t frames,
                                                      const skirt_upsample_options* o, float* points, float* normals,
                                                      size_t capacity, int32_t* counts) {
  return guard(ctx, [&] {
    check_animate_args(ctx, a, poses, points, normals, frames, "points", "normals");
    need(counts, "counts");
    const auto u = upsample_from(o);
    const size_t M = static_cast<size_t>(skirt::model::upsampled_max_points(a->avatar.num_points(), u));
    const size_t floats = size_t(frames) * M * 3;
    need_capacity(capacity, floats, "skirt_avatar_animate_upsampled: buffers hold");
    auto& an = animator_for(ctx, a, body);
    std::vector<float> p, t;
    copy_poses(a, body, poses, trans, frames, p, t);
    std::vector<std::vector<float>> xs, ns;
    an.animate_upsampled(p, t, frames, u, xs, ns);
    std::memset(points, 0, floats * sizeof(float));
    std::memset(normals, 0, floats * sizeof(float));
    for (int32_t f = 0; f < frames; ++f) {
      std::memcpy(points + f * M * 3, xs[f].data(), xs[f].size() * sizeof(float));
      std::memcpy(normals + f * M * 3, ns[f].data(), ns[f].size() * sizeof(float));
      counts[f] = static_cast<int32_t>(xs[f].size() / 3);
    }
  });
}

SKIRT_API void skirt_evaluate_options_init(skirt_evaluate_options* o) {
  if (!zero_init(o)) return;
}

SKIRT_API skirt_status skirt_avatar_evaluate_ex(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                                const skirt_dataset* ds, skirt_split split,
                                                const skirt_evaluate_options* o, skirt_metrics* out) {
  return guard(ctx, [&] {
    if (o) check_struct(o->struct_size, sizeof(skirt_evaluate_options), "skirt_evaluate_options");
    skirt::model::UpsampleOptions u;
    const bool up = o && o->upsample;
    if (up) u = upsample_from(o->upsample);
    evaluate_split(ctx, a, body, ds, split, up ? &u : nullptr, out, o ? o->progress : nullptr, o ? o->user : nullptr);
  });
}

SKIRT_API skirt_status skirt_avatar_evaluate_upsampled(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                                       const skirt_dataset* ds, skirt_split split,
                                                       const skirt_upsample_options* o, skirt_metrics* out) {
  return guard(ctx, [&] {
    const auto u = upsample_from(o);
    evaluate_split(ctx, a, body, ds, split, &u, out);
  });
}

}  // extern "C"
