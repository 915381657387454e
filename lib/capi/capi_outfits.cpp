// capi_outfits.cpp: several outfits in one avatar through the C API: multi-dataset training, the
// outfit list and selection, and fitting a new outfit to one scan.
#include <cstdio>
#include <filesystem>
#include <set>

#include "capi_internal.hpp"
#include "model/fit.hpp"
#include "model/outfits.hpp"
#include "synth/dataset.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

namespace {

// The caller's names, or the datasets' own (their folders' when those clash).
std::vector<std::string> outfit_names_of(const skirt_dataset* const* ds, const char* const* names, int32_t count) {
  std::vector<std::string> n;
  for (int32_t k = 0; k < count; ++k) {
    if (names) {
      need(names[k], "names[k]");
      n.push_back(names[k]);
    } else {
      n.push_back(ds[k]->outfit_name);
    }
  }
  if (!names && std::set<std::string>(n.begin(), n.end()).size() != n.size())
    for (int32_t k = 0; k < count; ++k) n[k] = ds[k]->folder_name;
  return n;
}

skirt::model::FitOptions fit_options_from(const skirt_fit_options* o) {
  need(o, "options");
  check_struct(o->struct_size, sizeof(skirt_fit_options), "skirt_fit_options");
  need(o->name, "options->name");
  skirt::model::FitOptions f;
  f.name = o->name;
  f.coarse_steps = o->coarse_steps;
  f.fine_steps = o->fine_steps;
  f.lr = o->lr;
  f.seed = o->seed;
  if (o->progress) {
    auto fn = o->progress;
    void* user = o->user;
    f.progress = [fn, user](const skirt::model::FitProgress& p) {
      char msg[128];
      std::snprintf(msg, sizeof msg, "step %d/%d loss %.4g", p.step + 1, p.steps, p.loss);
      return fn(p.stage.c_str(), double(p.step + 1) / p.steps, msg, user) == 0;
    };
  }
  return f;
}

// Fits and replaces the handle's avatar (and its animator, whose outfit list changed).
void fit_into(skirt_context* ctx, skirt_avatar* a, const skirt_body* body, const skirt::model::CaptureFrame& frame,
              const skirt_fit_options* o) {
  const auto f = fit_options_from(o);
  const skirt::body::BodyModel* model = body ? &body->model : nullptr;
  if (!model) {
    if (!a->own_body)
      a->own_body = std::make_unique<skirt::body::BodyModel>(skirt::model::body_from_spec(a->avatar.body_spec));
    model = a->own_body.get();
  }
  skirt::model::fit_outfit(*ctx->rt, a->avatar, *model, frame, f);
  a->animator.reset();
}

}  // namespace

extern "C" {

SKIRT_API skirt_status skirt_train_outfits(skirt_context* ctx, const skirt_dataset* const* datasets,
                                           const char* const* names, int32_t count, const skirt_train_options* o,
                                           skirt_avatar** out) {
  return guard(ctx, [&] {
    if (out) *out = nullptr;  // cleared on every failure, a NULL context included
    need_ctx(ctx);
    need(out, "out");
    need(datasets, "datasets");
    if (count < 1 || count > 1000) skirt::fail(ErrorCode::kInvalidArgument, "count must be in [1, 1000]");
    std::vector<skirt::model::Capture> caps;
    for (int32_t k = 0; k < count; ++k) {
      if (!datasets[k])
        skirt::fail(ErrorCode::kInvalidArgument, "datasets[" + std::to_string(k) + "]: dataset is NULL");
      caps.push_back(datasets[k]->train);
    }
    for (int32_t k = 1; k < count; ++k)
      if (datasets[k]->body_spec != datasets[0]->body_spec)
        skirt::fail(ErrorCode::kInvalidArgument, datasets[k]->folder + " is of another body than " +
                                                     datasets[0]->folder +
                                                     ": the outfits of one avatar share one body");
    const auto cfg = train_config_from(o);
    const auto to = train_options_from(o);
    auto res = skirt::model::train_outfits(*ctx->rt, cfg, caps, outfit_names_of(datasets, names, count),
                                           datasets[0]->body_spec, to);
    if (!res.finished) skirt::fail(ErrorCode::kCancelled, "training stopped before the end");
    auto a = std::make_unique<skirt_avatar>();
    a->avatar = std::move(res.avatar);
    *out = a.release();
  });
}

SKIRT_API skirt_status skirt_avatar_outfit_count(const skirt_avatar* a, int32_t* count) {
  return guard(nullptr, [&] {
    need_avatar(a);
    need(count, "count");
    *count = static_cast<int32_t>(skirt::model::outfit_names(a->avatar).size());
  });
}

SKIRT_API skirt_status skirt_avatar_outfit_name(const skirt_avatar* a, int32_t index, char* buf, size_t capacity,
                                                size_t* needed, int32_t* selected) {
  return guard(nullptr, [&] {
    need_avatar(a);
    const auto names = skirt::model::outfit_names(a->avatar);
    if (index < 0 || index >= static_cast<int32_t>(names.size()))
      skirt::fail(ErrorCode::kInvalidArgument, "outfit index " + std::to_string(index) + " out of range (" +
                                                   std::to_string(names.size()) + " outfits)");
    copy_out(names[index], buf, capacity, needed);
    if (selected) *selected = index == a->avatar.outfit ? 1 : 0;
  });
}

SKIRT_API skirt_status skirt_avatar_select_outfit(skirt_avatar* a, const char* name) {
  return guard(nullptr, [&] {
    need_avatar(a);
    need(name, "name");
    skirt::model::select_outfit(a->avatar, name);
    a->animator.reset();  // it holds the previous outfit's codes
  });
}

SKIRT_API void skirt_fit_options_init(skirt_fit_options* o) {
  if (!zero_init(o)) return;
  const skirt::model::FitOptions d;
  o->coarse_steps = d.coarse_steps;
  o->fine_steps = d.fine_steps;
  o->lr = d.lr;
  o->seed = d.seed;
}

SKIRT_API skirt_status skirt_avatar_fit(skirt_context* ctx, skirt_avatar* a, const skirt_body* body,
                                        const float* scan_points, const float* scan_normals, size_t count,
                                        const float* pose, size_t pose_count, const float* trans,
                                        const skirt_fit_options* o) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need_avatar(a);
    need(scan_points, "scan_points");
    need(scan_normals, "scan_normals");
    need(pose, "pose");
    if (count == 0) skirt::fail(ErrorCode::kInvalidSize, "the scan has no points");
    need_count(count, "count");
    if (pose_count == 0 || pose_count > 3 * 1000) skirt::fail(ErrorCode::kInvalidSize, "pose_count must be J*3");
    need_finite(scan_points, 3 * count, "scan_points");
    need_finite(scan_normals, 3 * count, "scan_normals");
    need_finite(pose, pose_count, "pose");
    if (trans) need_finite(trans, 3, "trans");
    skirt::model::CaptureFrame f;
    f.name = "scan";
    f.scan_points.assign(scan_points, scan_points + 3 * count);
    f.scan_normals.assign(scan_normals, scan_normals + 3 * count);
    f.pose.assign(pose, pose + pose_count);
    if (trans) f.trans.assign(trans, trans + 3);
    fit_into(ctx, a, body, f, o);
  });
}

SKIRT_API skirt_status skirt_avatar_fit_files(skirt_context* ctx, skirt_avatar* a, const char* scan_ply,
                                              const char* pose_npz, const skirt_fit_options* o) {
  return guard(ctx, [&] {
    need_ctx(ctx);
    need_avatar(a);
    need(scan_ply, "scan_ply");
    need(pose_npz, "pose_npz");
    fit_options_from(o);  // option errors before any file is read
    for (const char* path : {scan_ply, pose_npz})
      if (!std::filesystem::is_regular_file(path))
        skirt::fail(ErrorCode::kIo,
                    std::string(path) + ": no such file (the " + (path == scan_ply ? "scan" : "pose") + " to fit)");
    if (!a->own_body)
      a->own_body = std::make_unique<skirt::body::BodyModel>(skirt::model::body_from_spec(a->avatar.body_spec));
    skirt::synth::SubjectInfo info;
    info.joints = a->own_body->num_joints;
    info.shape_coefficients =
        a->avatar.body_spec.contains("betas") ? static_cast<int>(a->avatar.body_spec.at("betas").size()) : 0;
    skirt::synth::FrameFiles ff;
    ff.name = scan_ply;
    ff.ply = scan_ply;
    ff.npz = pose_npz;
    auto f = training_frame(skirt::synth::read_frame_files(ff, info));
    f.name = ff.name;
    fit_into(ctx, a, nullptr, f, o);
  });
}

}  // extern "C"
