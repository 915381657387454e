// skirt.hpp: the header-only C++ wrapper over the C API (skirt.h). RAII handles (move-only), and
// skirt::ApiError exceptions carrying the status and the context's message. Uses only the public C API.
#pragma once

#ifndef __cplusplus
#error "skirt.hpp is C++; C programs include skirt.h"
#endif

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "skirt.h"

namespace skirt {

// Thrown by every wrapper call whose C function did not return SKIRT_OK.
class ApiError : public std::runtime_error {
 public:
  ApiError(skirt_status s, const std::string& message) : std::runtime_error(message), status_(s) {}
  skirt_status status() const noexcept { return status_; }

 private:
  skirt_status status_;
};

namespace detail {
// Throws when s != SKIRT_OK, with the message from `last_error` (evaluated only after the call).
template <class F>
inline void check_with(skirt_status s, F last_error) {
  if (s != SKIRT_OK) {
    const char* m = last_error();
    throw ApiError(s, m && *m ? m : skirt_status_string(s));
  }
}
inline void check(skirt_status s) {
  check_with(s, [] { return skirt_last_error(); });
}
}  // namespace detail

inline std::string version() { return skirt_version_string(); }

inline std::vector<skirt_device_info> devices() {
  size_t n = 0;
  detail::check(skirt_device_count(&n));
  std::vector<skirt_device_info> out(n);
  for (size_t i = 0; i < n; ++i) {
    skirt_device_info_init(&out[i]);
    detail::check(skirt_device_get(i, &out[i]));
  }
  return out;
}

// Options with their defaults already set (the struct_size is filled in).
struct ContextOptions : skirt_context_options {
  ContextOptions() { skirt_context_options_init(this); }
};

class Context {
 public:
  explicit Context(const ContextOptions& o = ContextOptions()) { detail::check(skirt_context_create(&o, &ctx_)); }
  // Borrows a host application's cl_context / cl_command_queue (both retained by skirt).
  Context(void* cl_context, void* cl_queue, const ContextOptions& o = ContextOptions()) {
    detail::check(skirt_context_create_from_cl(cl_context, cl_queue, &o, &ctx_));
  }
  ~Context() { skirt_context_destroy(ctx_); }
  Context(Context&& o) noexcept : ctx_(std::exchange(o.ctx_, nullptr)) {}
  Context& operator=(Context&& o) noexcept {
    if (this != &o) {
      skirt_context_destroy(ctx_);
      ctx_ = std::exchange(o.ctx_, nullptr);
    }
    return *this;
  }
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  skirt_context* get() const { return ctx_; }
  // Throws ApiError with this context's last message when s != SKIRT_OK.
  void check(skirt_status s) const {
    detail::check_with(s, [this] { return skirt_context_last_error(ctx_); });
  }

  skirt_device_info device() const {
    skirt_device_info i;
    skirt_device_info_init(&i);
    check(skirt_context_device_info(ctx_, &i));
    return i;
  }
  std::string info_json() const {
    size_t need = 0;
    check(skirt_context_info_json(ctx_, nullptr, 0, &need));
    std::string s(need, '\0');
    check(skirt_context_info_json(ctx_, s.data(), s.size(), &need));
    s.resize(need - 1);
    return s;
  }
  void warmup() { check(skirt_context_warmup(ctx_)); }
  skirt_gemm_report gemm_selftest(uint64_t m = 0, uint64_t n = 0, uint64_t k = 0, int repeats = 5) {
    skirt_gemm_report r;
    skirt_gemm_report_init(&r);
    check(skirt_context_gemm_selftest(ctx_, m, n, k, repeats, &r));
    return r;
  }
  void tune(const skirt_tune_options& o) { check(skirt_context_tune(ctx_, &o)); }

 private:
  skirt_context* ctx_ = nullptr;
};

// Options structs with their defaults set.
struct ProceduralOptions : skirt_procedural_options {
  ProceduralOptions() { skirt_procedural_options_init(this); }
};
struct SynthOptions : skirt_synth_options {
  SynthOptions() { skirt_synth_options_init(this); }
};
struct TrainOptions : skirt_train_options {
  TrainOptions() { skirt_train_options_init(this); }
};
struct FitOptions : skirt_fit_options {
  FitOptions() { skirt_fit_options_init(this); }
};
struct RenderOptions : skirt_render_options {
  RenderOptions() { skirt_render_options_init(this); }
};
struct UpsampleOptions : skirt_upsample_options {
  UpsampleOptions() { skirt_upsample_options_init(this); }
};
struct EvaluateOptions : skirt_evaluate_options {
  EvaluateOptions() { skirt_evaluate_options_init(this); }
};
struct Metrics : skirt_metrics {
  Metrics() { skirt_metrics_init(this); }
};
struct RegionMetrics : skirt_region_metrics {
  RegionMetrics() { skirt_region_metrics_init(this); }
};

namespace detail {
// A move-only owner of a C handle with its destroy function.
template <class T, void (*Destroy)(T*)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(T* p) : p_(p) {}
  ~Handle() { Destroy(p_); }
  Handle(Handle&& o) noexcept : p_(std::exchange(o.p_, nullptr)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Destroy(p_);
      p_ = std::exchange(o.p_, nullptr);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  T* get() const { return p_; }

 protected:
  T* p_ = nullptr;
};
}  // namespace detail

class Body : public detail::Handle<skirt_body, skirt_body_destroy> {
 public:
  // Takes ownership of a handle from the C API.
  static Body adopt(skirt_body* b) { return Body(b); }
  static Body procedural(const ProceduralOptions& o = ProceduralOptions()) {
    skirt_body* b = nullptr;
    detail::check(skirt_body_create_procedural(&o, &b));
    return Body(b);
  }
  static Body load_npz(const std::string& path) {
    skirt_body* b = nullptr;
    detail::check(skirt_body_load_npz(path.c_str(), &b));
    return Body(b);
  }
  int num_vertices() const { return info(0); }
  int num_joints() const { return info(1); }
  int num_faces() const { return info(2); }
  // frames*V*3 posed vertices.
  std::vector<float> pose(Context& ctx, const std::vector<float>& poses, const std::vector<float>& trans = {}) const {
    const int frames = static_cast<int>(poses.size() / (3 * num_joints()));
    std::vector<float> v(static_cast<size_t>(frames) * num_vertices() * 3);
    ctx.check(skirt_body_pose(ctx.get(), p_, poses.data(), trans.empty() ? nullptr : trans.data(), frames, v.data(),
                              v.size()));
    return v;
  }

 private:
  explicit Body(skirt_body* b) : Handle(b) {}
  int info(int which) const {
    int32_t v[3] = {0, 0, 0};
    detail::check(skirt_body_info(p_, &v[0], &v[1], &v[2]));
    return v[which];
  }
};

class Dataset : public detail::Handle<skirt_dataset, skirt_dataset_destroy> {
 public:
  static Dataset open(const std::string& folder) {
    skirt_dataset* d = nullptr;
    detail::check(skirt_dataset_open(folder.c_str(), &d));
    return Dataset(d);
  }
  static Dataset synthesize(Context& ctx, const std::string& folder, const SynthOptions& o = SynthOptions()) {
    skirt_dataset* d = nullptr;
    ctx.check(skirt_dataset_synthesize(ctx.get(), folder.c_str(), &o, &d));
    return Dataset(d);
  }
  int frames(skirt_split split) const {
    int32_t n = 0;
    detail::check(skirt_dataset_frame_count(p_, split, &n));
    return n;
  }
  // Scan points and normals of one frame (n*3 floats each).
  void scan(skirt_split split, int frame, std::vector<float>& points, std::vector<float>& normals) const {
    size_t n = 0;
    detail::check(skirt_dataset_scan(p_, split, frame, nullptr, nullptr, 0, &n));
    points.resize(n * 3);
    normals.resize(n * 3);
    detail::check(skirt_dataset_scan(p_, split, frame, points.data(), normals.data(), points.size(), &n));
  }
  // J, the joint count of the dataset's body.
  int joints() const {
    int32_t j = 0;
    detail::check(skirt_dataset_joint_count(p_, &j));
    return j;
  }
  // Pose (J*3) and translation (3) of one frame.
  void pose(skirt_split split, int frame, std::vector<float>& pose, std::vector<float>& trans) const {
    this->pose(split, frame, joints(), pose, trans);
  }
  void pose(skirt_split split, int frame, int joints, std::vector<float>& pose, std::vector<float>& trans) const {
    pose.resize(static_cast<size_t>(joints) * 3);
    trans.resize(3);
    detail::check(skirt_dataset_pose(p_, split, frame, pose.data(), pose.size(), trans.data()));
  }

 private:
  explicit Dataset(skirt_dataset* d) : Handle(d) {}
};

class Avatar : public detail::Handle<skirt_avatar, skirt_avatar_destroy> {
 public:
  static Avatar train(Context& ctx, const Dataset& data, const TrainOptions& o = TrainOptions()) {
    skirt_avatar* a = nullptr;
    ctx.check(skirt_train(ctx.get(), data.get(), &o, &a));
    return Avatar(a);
  }
  // One avatar over several datasets of one body, one outfit each; names empty: the datasets' own.
  static Avatar train(Context& ctx, const std::vector<const Dataset*>& data, const std::vector<std::string>& names = {},
                      const TrainOptions& o = TrainOptions()) {
    std::vector<const skirt_dataset*> ds;
    for (const Dataset* d : data) ds.push_back(d ? d->get() : nullptr);
    std::vector<const char*> n;
    for (const auto& s : names) n.push_back(s.c_str());
    skirt_avatar* a = nullptr;
    ctx.check(skirt_train_outfits(ctx.get(), ds.data(), names.empty() ? nullptr : n.data(),
                                  static_cast<int32_t>(ds.size()), &o, &a));
    return Avatar(a);
  }
  static Avatar load(const std::string& path) {
    skirt_avatar* a = nullptr;
    detail::check(skirt_avatar_load(path.c_str(), &a));
    return Avatar(a);
  }
  void save(const std::string& path) const { detail::check(skirt_avatar_save(p_, path.c_str())); }
  // The body it was trained on (rebuilt from the avatar's description).
  Body body() const {
    skirt_body* b = nullptr;
    detail::check(skirt_avatar_body(p_, &b));
    return Body::adopt(b);
  }
  int num_points() const {
    int32_t n = 0;
    detail::check(skirt_avatar_num_points(p_, &n));
    return n;
  }
  // The outfits in training order, and which one animation and evaluation use.
  std::vector<std::string> outfits() const {
    int32_t n = 0;
    detail::check(skirt_avatar_outfit_count(p_, &n));
    std::vector<std::string> names;
    for (int32_t i = 0; i < n; ++i) {
      size_t need = 0;
      detail::check(skirt_avatar_outfit_name(p_, i, nullptr, 0, &need, nullptr));
      std::string s(need, '\0');
      detail::check(skirt_avatar_outfit_name(p_, i, &s[0], s.size(), &need, nullptr));
      s.resize(need ? need - 1 : 0);
      names.push_back(s);
    }
    return names;
  }
  std::string selected_outfit() const {
    const auto names = outfits();
    for (size_t i = 0; i < names.size(); ++i) {
      size_t need = 0;
      int32_t sel = 0;
      std::string s(names[i].size() + 1, '\0');
      detail::check(skirt_avatar_outfit_name(p_, static_cast<int32_t>(i), &s[0], s.size(), &need, &sel));
      if (sel) return names[i];
    }
    return names.empty() ? std::string() : names[0];
  }
  void select_outfit(const std::string& name) { detail::check(skirt_avatar_select_outfit(p_, name.c_str())); }
  // A new outfit (o.name) fitted to one scan (points and normals N*3) in its body pose (J*3, trans 3 or empty).
  void fit(Context& ctx, const std::vector<float>& scan_points, const std::vector<float>& scan_normals,
           const std::vector<float>& pose, const std::vector<float>& trans, const FitOptions& o,
           const Body* body = nullptr) {
    if (scan_normals.size() != scan_points.size())
      throw ApiError(SKIRT_ERROR_INVALID_SIZE, "scan_points and scan_normals differ in size");
    ctx.check(skirt_avatar_fit(ctx.get(), p_, body ? body->get() : nullptr, scan_points.data(), scan_normals.data(),
                               scan_points.size() / 3, pose.data(), pose.size(), trans.empty() ? nullptr : trans.data(),
                               &o));
  }
  // The same from a dataset frame's files (scan .ply, pose .npz).
  void fit(Context& ctx, const std::string& scan_ply, const std::string& pose_npz, const FitOptions& o) {
    ctx.check(skirt_avatar_fit_files(ctx.get(), p_, scan_ply.c_str(), pose_npz.c_str(), &o));
  }
  // Animates frames = poses.size() / (3 * joints); points and normals get frames*N*3 floats.
  void animate(Context& ctx, const std::vector<float>& poses, const std::vector<float>& trans, int frames,
               std::vector<float>& points, std::vector<float>& normals, const Body* body = nullptr) {
    points.resize(static_cast<size_t>(frames) * num_points() * 3);
    normals.resize(points.size());
    ctx.check(skirt_avatar_animate(ctx.get(), p_, body ? body->get() : nullptr, poses.data(),
                                   trans.empty() ? nullptr : trans.data(), frames, points.data(), normals.data(),
                                   points.size()));
  }
  Metrics evaluate(Context& ctx, const Dataset& data, skirt_split split, const Body* body = nullptr) {
    Metrics m;
    ctx.check(skirt_avatar_evaluate(ctx.get(), p_, body ? body->get() : nullptr, data.get(), split, &m));
    return m;
  }
  // With progress (o.progress, o.user; nonzero from it cancels: ApiError SKIRT_ERROR_CANCELLED) and,
  // when o.upsample is set, of the adaptively upsampled clouds.
  Metrics evaluate(Context& ctx, const Dataset& data, skirt_split split, const EvaluateOptions& o,
                   const Body* body = nullptr) {
    Metrics m;
    ctx.check(skirt_avatar_evaluate_ex(ctx.get(), p_, body ? body->get() : nullptr, data.get(), split, &o, &m));
    return m;
  }
  // Animates with adaptive upsampling: one [n_f][3] points / normals vector per frame.
  void animate_upsampled(Context& ctx, const std::vector<float>& poses, const std::vector<float>& trans, int frames,
                         const UpsampleOptions& o, std::vector<std::vector<float>>& points,
                         std::vector<std::vector<float>>& normals, const Body* body = nullptr) {
    int32_t M = 0;
    detail::check(skirt_avatar_upsampled_max_points(p_, &o, &M));
    std::vector<float> p(static_cast<size_t>(frames) * M * 3), n(p.size());
    std::vector<int32_t> counts(frames);
    ctx.check(skirt_avatar_animate_upsampled(ctx.get(), p_, body ? body->get() : nullptr, poses.data(),
                                             trans.empty() ? nullptr : trans.data(), frames, &o, p.data(), n.data(),
                                             p.size(), counts.data()));
    points.assign(frames, {});
    normals.assign(frames, {});
    for (int f = 0; f < frames; ++f) {
      const auto b = p.begin() + static_cast<size_t>(f) * M * 3;
      points[f].assign(b, b + static_cast<size_t>(counts[f]) * 3);
      const auto c = n.begin() + static_cast<size_t>(f) * M * 3;
      normals[f].assign(c, c + static_cast<size_t>(counts[f]) * 3);
    }
  }
  Metrics evaluate_upsampled(Context& ctx, const Dataset& data, skirt_split split, const UpsampleOptions& o,
                             const Body* body = nullptr) {
    Metrics m;
    ctx.check(skirt_avatar_evaluate_upsampled(ctx.get(), p_, body ? body->get() : nullptr, data.get(), split, &o, &m));
    return m;
  }
  // The metrics split by body region (skirt_region; names from skirt_region_name).
  RegionMetrics evaluate_regions(Context& ctx, const Dataset& data, skirt_split split, const Body* body = nullptr) {
    RegionMetrics m;
    ctx.check(skirt_avatar_evaluate_regions(ctx.get(), p_, body ? body->get() : nullptr, data.get(), split, &m));
    return m;
  }

 private:
  explicit Avatar(skirt_avatar* a) : Handle(a) {}
};

// The posed naked body as the prediction on a dataset split (the yardstick of clothed avatars).
inline Metrics evaluate_naked_body(Context& ctx, const Dataset& data, skirt_split split, const Body* body = nullptr) {
  Metrics m;
  ctx.check(skirt_body_evaluate(ctx.get(), body ? body->get() : nullptr, data.get(), split, &m));
  return m;
}

// A pose sequence (BVH retargeted to the body, or a pose-sequence .npz): frames*J*3 poses, frames*3 trans.
inline int load_motion(const Body& body, const std::string& path, std::vector<float>& poses, std::vector<float>& trans,
                       int stride = 1, int max_frames = 0) {
  int32_t frames = 0;
  detail::check(skirt_motion_load(body.get(), path.c_str(), stride, max_frames, nullptr, nullptr, 0, &frames));
  poses.resize(static_cast<size_t>(frames) * body.num_joints() * 3);
  trans.resize(static_cast<size_t>(frames) * 3);
  detail::check(skirt_motion_load(body.get(), path.c_str(), stride, max_frames, poses.data(), trans.data(),
                                  poses.size(), &frames));
  return frames;
}

// Reads a PLY; normals come back empty when the file has none.
inline void read_ply(const std::string& path, std::vector<float>& points, std::vector<float>& normals) {
  size_t n = 0;
  int32_t has = 0;
  detail::check(skirt_ply_read(path.c_str(), nullptr, nullptr, 0, &n, &has));
  points.resize(n * 3);
  normals.resize(n * 3);
  detail::check(skirt_ply_read(path.c_str(), points.data(), normals.data(), points.size(), &n, &has));
  if (!has) normals.clear();
}

inline void write_ply(const std::string& path, const std::vector<float>& points, const std::vector<float>& normals) {
  detail::check(
      skirt_ply_write(path.c_str(), points.data(), normals.empty() ? nullptr : normals.data(), points.size() / 3));
}
inline void render_png(const std::string& path, const std::vector<float>& points, const std::vector<float>& normals,
                       const RenderOptions& o = RenderOptions()) {
  detail::check(
      skirt_render_png(points.data(), normals.empty() ? nullptr : normals.data(), points.size() / 3, &o, path.c_str()));
}
struct MeshOptions : skirt_mesh_options {
  MeshOptions() { skirt_mesh_options_init(this); }
};

// A triangle mesh from skirt_points_to_mesh, copied out on construction.
class Mesh : public detail::Handle<skirt_mesh, skirt_mesh_destroy> {
 public:
  // Screened Poisson reconstruction of oriented points (points and normals n*3 floats).
  static Mesh from_points(Context& ctx, const std::vector<float>& points, const std::vector<float>& normals,
                          const MeshOptions& o = MeshOptions()) {
    skirt_mesh* m = nullptr;
    ctx.check(skirt_points_to_mesh(ctx.get(), points.data(), normals.empty() ? nullptr : normals.data(),
                                   points.size() / 3, &o, &m));
    return Mesh(m);
  }
  std::vector<float> vertices() const {
    std::vector<float> v(num_vertices() * 3);
    detail::check(skirt_mesh_vertices(p_, v.data(), nullptr, v.size()));
    return v;
  }
  std::vector<float> normals() const {
    std::vector<float> n(num_vertices() * 3);
    detail::check(skirt_mesh_vertices(p_, nullptr, n.data(), n.size()));
    return n;
  }
  std::vector<int32_t> faces() const {
    size_t f = 0;
    detail::check(skirt_mesh_size(p_, nullptr, &f));
    std::vector<int32_t> idx(f * 3);
    detail::check(skirt_mesh_faces(p_, idx.data(), idx.size()));
    return idx;
  }
  size_t num_vertices() const {
    size_t v = 0;
    detail::check(skirt_mesh_size(p_, &v, nullptr));
    return v;
  }
  void write(const std::string& path) const { detail::check(skirt_mesh_write(p_, path.c_str())); }
  void render_png(const std::string& path, const RenderOptions& o = RenderOptions()) const {
    detail::check(skirt_mesh_render_png(p_, &o, path.c_str()));
  }

 private:
  explicit Mesh(skirt_mesh* m) : Handle(m) {}
};

inline std::string config_json(const TrainOptions& o) {
  size_t need = 0;
  detail::check(skirt_config_json(&o, nullptr, 0, &need));
  std::string s(need, '\0');
  detail::check(skirt_config_json(&o, s.data(), s.size(), &need));
  s.resize(need - 1);
  return s;
}

}  // namespace skirt
