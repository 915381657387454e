// capi_internal.hpp: what every C API translation unit shares: the skirt_context struct behind the
// opaque handle, and the guard that turns internal exceptions into a skirt_status plus a message.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <new>
#include <nlohmann/json.hpp>
#include <string>

#include "base/error.hpp"
#include "body/body_model.hpp"
#include "body/posing.hpp"
#include "model/avatar.hpp"
#include "model/capture.hpp"
#include "model/trainer.hpp"
#include "runtime/runtime.hpp"
#include "skirt.h"
#include "synth/dataset.hpp"

namespace skirt::capi {
// A process-wide serial number for handles, so caches never mistake a new handle at a reused address
// for the old one.
uint64_t next_serial();
}  // namespace skirt::capi

struct skirt_context {
  uint64_t serial = skirt::capi::next_serial();
  std::unique_ptr<skirt::Runtime> rt;
  std::string last_error;
  std::string scratch;  // backing store for strings returned to the caller
};

struct skirt_body {
  uint64_t serial = skirt::capi::next_serial();
  skirt::body::BodyModel model;
  nlohmann::json spec;  // how to rebuild it ({"kind": "procedural", ...} or {"kind": "npz", ...})
};

struct skirt_dataset {
  std::string folder;
  std::string outfit_name, folder_name;  // subject.json's outfit when a valid name, else the folder's; the folder's
  nlohmann::json body_spec;
  skirt::body::BodyModel body;
  skirt::model::Capture train, test;  // each holds the body too (shared data is small)
  const skirt::model::Capture& split(skirt_split s) const { return s == SKIRT_SPLIT_TEST ? test : train; }
};

struct skirt_avatar {
  skirt::model::Avatar avatar;
  std::unique_ptr<skirt::body::BodyModel> own_body;  // rebuilt from the avatar's spec on first need
  // The animator is tied to one context and one body (by serial; 0: the avatar's own body); rebuilt
  // when either changes.
  std::unique_ptr<skirt::model::Animator> animator;
  uint64_t animator_ctx = 0, animator_body = 0;
};

namespace skirt::capi {

// Records a failure on the thread (and on ctx, when given) and returns its status.
skirt_status record(skirt_context* ctx, skirt_status s, const std::string& message);
// Clears the thread's and ctx's last error (guard does it when a call succeeds).
void clear(skirt_context* ctx);

// Runs f(); on success clears the last error (the thread's and ctx's) and returns SKIRT_OK; maps
// skirt::Error / std::bad_alloc / anything else to a status with its message.
template <class F>
skirt_status guard(skirt_context* ctx, F&& f) noexcept {
  try {
    f();
    clear(ctx);
    return SKIRT_OK;
  } catch (const skirt::Error& e) {
    return record(ctx, static_cast<skirt_status>(e.code()), e.what());
  } catch (const std::bad_alloc&) {
    return record(ctx, SKIRT_ERROR_OUT_OF_MEMORY, "out of host memory");
  } catch (const std::exception& e) {
    return record(ctx, SKIRT_ERROR_INTERNAL, std::string("internal error: ") + e.what());
  } catch (...) {
    return record(ctx, SKIRT_ERROR_INTERNAL, "internal error: unknown exception");
  }
}

// The training config and options of a caller's skirt_train_options (NULL: the defaults).
skirt::model::ModelConfig train_config_from(const skirt_train_options* o);
skirt::model::TrainOptions train_options_from(const skirt_train_options* o);

// The avatar's animator for (ctx, body or the avatar's own body), created on demand.
skirt::model::Animator& animator_for(skirt_context* ctx, skirt_avatar* a, const skirt_body* body);

// Throws kInvalidSize when a caller's buffer of `capacity` elements is smaller than the `need` the call
// writes; `what` names the call and the buffer with its verb ("skirt_dataset_scan: buffers hold").
// A stored frame (scan and fitted body) as the trainer's and the fitter's input.
inline skirt::model::CaptureFrame training_frame(skirt::synth::CaptureFrame&& f) {
  skirt::model::CaptureFrame c;
  c.name = std::move(f.name);
  c.scan_points = std::move(f.points);
  c.scan_normals = std::move(f.normals);
  c.pose = std::move(f.poses);
  c.trans = std::move(f.trans);
  return c;
}

// The body of every skirt_*_init: zero the struct and set its size field; false for NULL (a no-op).
template <class T>
bool zero_init(T* o) {
  if (!o) return false;
  std::memset(o, 0, sizeof(*o));
  o->struct_size = sizeof(*o);
  return true;
}

inline void need_capacity(size_t capacity, size_t need, const char* what, const char* unit = "floats") {
  if (capacity < need)
    skirt::fail(skirt::ErrorCode::kInvalidSize, std::string(what) + " " + std::to_string(capacity) + " " + unit +
                                                    ", the call needs " + std::to_string(need));
}

// Throws kInvalidArgument naming `what` when p is NULL.
inline void need(const void* p, const char* what) {
  if (!p) skirt::fail(skirt::ErrorCode::kInvalidArgument, std::string(what) + " is NULL");
}

// Throws kInvalidValue naming `what` and the element when one of p[0..n) is NaN/Inf.
// per > 0: the array holds frames of `per` values, and the message names the frame.
inline void need_finite(const float* p, size_t n, const char* what, size_t per = 0) {
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i]))
      skirt::fail(skirt::ErrorCode::kInvalidValue, per ? std::string(what) + ": frame " + std::to_string(i / per) +
                                                             ", value " + std::to_string(i % per) + " is NaN/Inf"
                                                       : std::string(what) + "[" + std::to_string(i) + "] is NaN/Inf");
}

// A caller's poses (frames x joints x 3 axis-angles) and optional translations (frames x 3), checked
// finite (the message names the first bad frame) and copied into a batch.
inline skirt::body::PoseBatch checked_pose_batch(const float* poses, const float* trans, int32_t frames, size_t joints,
                                                 const char* what = "poses") {
  const size_t per = joints * 3, n = size_t(frames) * per;
  need_finite(poses, n, what, per);
  if (trans) need_finite(trans, size_t(frames) * 3, "trans", 3);
  skirt::body::PoseBatch pb;
  pb.frames = frames;
  pb.poses.assign(poses, poses + n);
  if (trans) pb.trans.assign(trans, trans + size_t(frames) * 3);
  return pb;
}

// Throws kInvalidSize when a caller's point count is beyond any real cloud (so that 3 * n cannot wrap and
// nothing is read from a length that cannot be true).
inline void need_count(size_t n, const char* what) {
  constexpr size_t kMaxPoints = size_t(1) << 31;
  if (n > kMaxPoints)
    skirt::fail(skirt::ErrorCode::kInvalidSize, std::string(what) + ": " + std::to_string(n) +
                                                    " points is too many (at most " + std::to_string(kMaxPoints) + ")");
}

// The integer a C caller passed for an enum, read from its bytes: converting an out-of-range value to
// the C++ enum type (or even loading it as one) is undefined, so enums are validated as integers first.
template <class E>
int32_t enum_int(const E& e) {
  static_assert(sizeof(E) == sizeof(int32_t), "C enums are int-sized");
  int32_t v;
  std::memcpy(&v, &e, sizeof v);
  return v;
}

// The split after checking its integer value (kInvalidArgument otherwise).
inline skirt_split checked_split(const skirt_split& s) {
  const int32_t v = enum_int(s);
  if (v != SKIRT_SPLIT_TRAIN && v != SKIRT_SPLIT_TEST)
    skirt::fail(skirt::ErrorCode::kInvalidArgument,
                "unknown split " + std::to_string(v) + " (valid: SKIRT_SPLIT_TRAIN = 0, SKIRT_SPLIT_TEST = 1)");
  return static_cast<skirt_split>(v);
}

// Copies s into a fixed char array, truncating and NUL-terminating.
template <size_t N>
void copy_str(char (&dst)[N], const std::string& s) {
  const size_t n = s.size() < N - 1 ? s.size() : N - 1;
  s.copy(dst, n);
  dst[n] = '\0';
}

// Checks an options struct's size field: it must cover at least `min_size` bytes (the first version).
void check_struct(uint32_t struct_size, size_t min_size, const char* what);

// Fills a caller-owned skirt_device_info (its struct_size checked) from the internal description.
void fill_device_info(const skirt::DeviceInfo& d, skirt_device_info* info);

// Throws kInvalidArgument unless ctx is a live context.
inline void need_ctx(const skirt_context* ctx) {
  if (!ctx || !ctx->rt) skirt::fail(skirt::ErrorCode::kInvalidArgument, "context handle is NULL");
}
// Throw kInvalidArgument naming the handle when it is NULL.
inline void need_avatar(const skirt_avatar* a) {
  if (!a) skirt::fail(skirt::ErrorCode::kInvalidArgument, "avatar handle is NULL");
}
inline void need_body(const skirt_body* b) {
  if (!b) skirt::fail(skirt::ErrorCode::kInvalidArgument, "body handle is NULL");
}
inline void need_ds(const skirt_dataset* d) {
  if (!d) skirt::fail(skirt::ErrorCode::kInvalidArgument, "dataset handle is NULL");
}
// An evaluation's metrics into the caller's skirt_metrics (its struct_size checked by the caller).
inline void fill_metrics(const skirt::model::EvalResult& r, int32_t frames, skirt_metrics* out) {
  out->cd = r.metrics.cd, out->s2m = r.metrics.s2m, out->m2s = r.metrics.m2s, out->nml = r.metrics.nml;
  out->radius_mean = r.radius_mean, out->radius_std = r.radius_std;
  out->frames = frames;
}
// Copies a string into a caller buffer (capacity bytes with NUL); *needed gets the full size.
void copy_out(const std::string& s, char* buf, size_t capacity, size_t* needed);

}  // namespace skirt::capi
