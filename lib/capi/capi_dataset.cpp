// capi_dataset.cpp: datasets through the C API: synthesis (lib/synth) into a dataset folder, and
// opening a folder (ours or ReSynth/CAPE-style npz frames) into training captures.
#include <cctype>
#include <cstring>
#include <filesystem>

#include "capi_internal.hpp"
#include "model/outfits.hpp"
#include "synth/dataset.hpp"
#include "synth/synthesize.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

namespace {

// The body a dataset names: the procedural body with its params, or a user model file.
nlohmann::json body_spec_of(const skirt::synth::SubjectInfo& info, const std::string& root) {
  if (info.body_model == "procedural") {
    nlohmann::json s = {{"kind", "procedural"}};
    for (const char* k : {"height", "girth", "hips", "target_vertices"})
      if (info.body_params.contains(k)) s[k] = info.body_params[k];
    return s;
  }
  if (info.body_params.contains("model_path")) {
    std::string p = info.body_params["model_path"].get<std::string>();
    if (!p.empty() && p[0] != '/') p = root + "/" + p;
    return {{"kind", "npz"}, {"path", p}};
  }
  skirt::fail(ErrorCode::kFormat, root + "/subject.json: body_model '" + info.body_model +
                                      "' needs body_model.params.model_path (the user's SMPL-family .npz)");
}

// A valid outfit name from a folder's last component (other characters as '_').
std::string folder_outfit_name(std::string folder) {
  while (folder.size() > 1 && folder.back() == '/') folder.pop_back();
  std::string n = std::filesystem::path(folder).filename().string();
  for (char& c : n)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  if (n.size() > 64) n.resize(64);
  return n.empty() || n == "." || n == ".." ? "default" : n;
}

std::unique_ptr<skirt_dataset> load(const std::string& folder) {
  const auto ds = skirt::synth::open_dataset(folder);
  auto out = std::make_unique<skirt_dataset>();
  out->folder = folder;
  out->folder_name = folder_outfit_name(folder);
  out->outfit_name = out->folder_name;
  try {
    skirt::model::check_outfit_name(ds.info.outfit, "outfit");
    out->outfit_name = ds.info.outfit;
  } catch (const skirt::Error&) {  // free text: the folder's name instead
  }
  out->body_spec = body_spec_of(ds.info, folder);
  out->body = skirt::model::body_from_spec(out->body_spec);
  if (out->body.num_joints != ds.info.joints && ds.layout == skirt::synth::DatasetLayout::kSkirt)
    skirt::fail(ErrorCode::kFormat, folder + "/subject.json: " + std::to_string(ds.info.joints) +
                                        " joints, the body model has " + std::to_string(out->body.num_joints));
  for (const std::string split : {"train", "test"}) {
    auto& cap = split == "train" ? out->train : out->test;
    cap.body = out->body;
    const int n = ds.num_frames(split);
    for (int i = 0; i < n; ++i) {
      auto f = skirt::synth::load_frame(ds, split, i);
      if (cap.betas.empty()) cap.betas = f.betas;
      cap.frames.push_back(training_frame(std::move(f)));
    }
  }
  if (out->train.frames.empty()) skirt::fail(ErrorCode::kFormat, folder + ": the dataset has no train frames");
  return out;
}

// split by reference: a C caller's out-of-range value may not be loaded as the enum (checked_split
// reads its bytes).
const skirt::model::CaptureFrame& frame_of(const skirt_dataset* d, const skirt_split& split, int32_t frame) {
  need_ds(d);
  const auto& c = d->split(checked_split(split));
  if (frame < 0 || frame >= static_cast<int32_t>(c.frames.size()))
    skirt::fail(ErrorCode::kInvalidArgument,
                "frame " + std::to_string(frame) + " out of range (" + std::to_string(c.frames.size()) + " frames)");
  return c.frames[frame];
}

}  // namespace

extern "C" {

SKIRT_API void skirt_synth_options_init(skirt_synth_options* o) {
  if (!zero_init(o)) return;
  o->outfit = "long_dress";
  o->train_frames = 120;
  o->test_frames = 40;
  o->scan_points = 40000;
  o->seed = 1;
  o->use_bvh = 1;
}

SKIRT_API skirt_status skirt_dataset_synthesize(skirt_context* ctx, const char* folder, const skirt_synth_options* o,
                                                skirt_dataset** out) {
  return guard(ctx, [&] {
    if (out) *out = nullptr;  // cleared on every failure, a NULL context included
    need_ctx(ctx);
    need(folder, "folder");
    need(out, "out");
    skirt_synth_options d;
    skirt_synth_options_init(&d);
    if (!o) o = &d;
    check_struct(o->struct_size, sizeof(skirt_synth_options), "skirt_synth_options");
    if (o->train_frames < 1 || o->test_frames < 1)
      skirt::fail(ErrorCode::kInvalidArgument, "train_frames and test_frames must be >= 1");
    using namespace skirt::synth;
    SynthOptions so;
    so.outfit = parse_outfit(o->outfit ? o->outfit : "long_dress");
    so.seed = o->seed;
    so.use_bvh = o->use_bvh != 0;
    so.scan.points = o->scan_points;
    so.scan.raw = o->raw_scan != 0;
    SynthesizeOptions ds;
    ds.test_frames = o->test_frames;
    ds.store_body_vertices = false;
    if (o->progress)
      ds.progress = [o](int done, int total, const std::string& msg) {
        return o->progress("synth", double(done) / total, msg.c_str(), o->user) == 0;
      };
    so.frames = o->train_frames;
    synthesize_dataset(folder, so, skirt::body::ProceduralBodyParams{}, ds);
    *out = load(folder).release();
  });
}

SKIRT_API skirt_status skirt_dataset_open(const char* folder, skirt_dataset** out) {
  return guard(nullptr, [&] {
    need(folder, "folder");
    need(out, "out");
    *out = nullptr;
    *out = load(folder).release();
  });
}

SKIRT_API void skirt_dataset_destroy(skirt_dataset* d) { delete d; }

SKIRT_API skirt_status skirt_dataset_frame_count(const skirt_dataset* d, skirt_split split, int32_t* frames) {
  return guard(nullptr, [&] {
    need_ds(d);
    need(frames, "frames");
    *frames = static_cast<int32_t>(d->split(checked_split(split)).frames.size());
  });
}

SKIRT_API skirt_status skirt_dataset_scan(const skirt_dataset* d, skirt_split split, int32_t frame, float* points,
                                          float* normals, size_t capacity, size_t* count) {
  return guard(nullptr, [&] {
    need(count, "count");
    const auto& f = frame_of(d, split, frame);
    *count = f.scan_points.size() / 3;
    if (points || normals) {
      need_capacity(capacity, f.scan_points.size(), "skirt_dataset_scan: buffers hold");
      if (points) std::memcpy(points, f.scan_points.data(), f.scan_points.size() * sizeof(float));
      if (normals) std::memcpy(normals, f.scan_normals.data(), f.scan_normals.size() * sizeof(float));
    }
  });
}

SKIRT_API skirt_status skirt_dataset_joint_count(const skirt_dataset* d, int32_t* joints) {
  return guard(nullptr, [&] {
    need_ds(d);
    need(joints, "joints");
    *joints = d->body.num_joints;
  });
}

SKIRT_API skirt_status skirt_dataset_pose(const skirt_dataset* d, skirt_split split, int32_t frame, float* pose,
                                          size_t capacity, float trans[3]) {
  return guard(nullptr, [&] {
    need(pose, "pose");
    need(trans, "trans");
    const auto& f = frame_of(d, split, frame);
    need_capacity(capacity, f.pose.size(), "skirt_dataset_pose: pose holds");
    std::memcpy(pose, f.pose.data(), f.pose.size() * sizeof(float));
    for (int i = 0; i < 3; ++i) trans[i] = f.trans.size() == 3 ? f.trans[i] : 0.f;
  });
}

}  // extern "C"
