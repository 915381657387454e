// test_capi_avatar.cpp: training and avatars through the C API on a tiny dataset and config: options,
// config JSON, progress/cancellation, checkpoints, save/load (damaged, truncated and newer files),
// animation into host buffers and into the caller's cl_mem (NULLs, small buffers, NaN poses),
// evaluation and metrics. The test links OpenCL itself, as a host that owns cl_mem buffers would.
#include <gtest/gtest.h>
#include <unistd.h>

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <cmath>
#include <cstddef>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "file_bytes.hpp"
#include "skirt.h"

namespace fs = std::filesystem;

namespace {

const char* kTiny =
    R"({"batch": 2, "scan_points": 800, "coarse": {"query_res": 32, "epochs": 1, "code_dim": 16, "width": 32},
        "fine": {"query_res": 32, "epochs": 1, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
                 "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 10},
        "field": {"res_xy": 16, "res_z": 8}})";

using skirt::test::slurp;
using skirt::test::spit;

class CapiAvatar : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("skirt_capi_avatar_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
    ASSERT_EQ(skirt_body_create_procedural(nullptr, &body_), SKIRT_OK);
    skirt_synth_options so;
    skirt_synth_options_init(&so);
    so.outfit = "short_skirt";
    so.train_frames = 2, so.test_frames = 1, so.scan_points = 1500, so.use_bvh = 0;
    ASSERT_EQ(skirt_dataset_synthesize(ctx_, (dir_ / "data").string().c_str(), &so, &ds_), SKIRT_OK)
        << skirt_context_last_error(ctx_);
    skirt_train_options to;
    skirt_train_options_init(&to);
    to.overrides_json = kTiny;
    ASSERT_EQ(skirt_train(ctx_, ds_, &to, &avatar_), SKIRT_OK) << skirt_context_last_error(ctx_);
    ASSERT_EQ(skirt_avatar_num_points(avatar_, &N_), SKIRT_OK);
  }
  static void TearDownTestSuite() {
    skirt_avatar_destroy(avatar_);
    skirt_dataset_destroy(ds_);
    skirt_body_destroy(body_);
    skirt_context_destroy(ctx_);
    fs::remove_all(dir_);
  }
  static std::vector<float> test_pose() {
    std::vector<float> pose(72);
    float trans[3];
    EXPECT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 0, pose.data(), pose.size(), trans), SKIRT_OK);
    return pose;
  }
  static skirt_status load(const fs::path& p) {
    skirt_avatar* a = reinterpret_cast<skirt_avatar*>(1);
    const skirt_status s = skirt_avatar_load(p.string().c_str(), &a);
    EXPECT_EQ(s == SKIRT_OK, a != nullptr);
    skirt_avatar_destroy(a);
    return s;
  }
  static skirt_context* ctx_;
  static skirt_body* body_;
  static skirt_dataset* ds_;
  static skirt_avatar* avatar_;
  static int32_t N_;
  static fs::path dir_;
};
skirt_context* CapiAvatar::ctx_ = nullptr;
skirt_body* CapiAvatar::body_ = nullptr;
skirt_dataset* CapiAvatar::ds_ = nullptr;
skirt_avatar* CapiAvatar::avatar_ = nullptr;
int32_t CapiAvatar::N_ = 0;
fs::path CapiAvatar::dir_;

}  // namespace

TEST_F(CapiAvatar, TrainOptionsAndConfigJson) {
  skirt_train_options_init(nullptr);
  skirt_train_options o;
  skirt_train_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_EQ(o.resume, 1);
  EXPECT_EQ(o.preset, nullptr);
  size_t need = 0;
  ASSERT_EQ(skirt_config_json(nullptr, nullptr, 0, &need), SKIRT_OK);  // NULL options: the defaults
  std::string def(need, '\0');
  ASSERT_EQ(skirt_config_json(nullptr, def.data(), def.size(), &need), SKIRT_OK);
  EXPECT_NE(def.find("\"quick\""), std::string::npos);
  o.overrides_json = kTiny;
  o.method = "pop";
  ASSERT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_OK);
  std::string s(need, '\0');
  ASSERT_EQ(skirt_config_json(&o, s.data(), s.size(), &need), SKIRT_OK);
  EXPECT_NE(s.find("\"pop\""), std::string::npos);
  EXPECT_NE(s.find("\"unet_nf\": 4"), std::string::npos) << s;
  char small[8];
  EXPECT_EQ(skirt_config_json(&o, small, sizeof small, &need), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(std::strlen(small), 7u);
  o.overrides_json = R"({"fine": {"epochz": 1}})";
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_last_error()).find("epochs"), std::string::npos) << skirt_last_error();
  o.overrides_json = "[1, 2]";
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  o.overrides_json = "{ not json";
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  o.overrides_json = nullptr;
  o.preset = "huge";
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  o.preset = nullptr;
  o.method = "nonsense";
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  o.method = nullptr;
  o.struct_size = 4;
  EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiAvatar, TrainRejectsBadArgumentsAndCancels) {
  skirt_train_options o;
  skirt_train_options_init(&o);
  o.overrides_json = kTiny;
  skirt_avatar* a = reinterpret_cast<skirt_avatar*>(1);
  EXPECT_EQ(skirt_train(nullptr, ds_, &o, &a), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_train(ctx_, nullptr, &o, &a), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(a, nullptr);
  EXPECT_EQ(skirt_train(ctx_, ds_, &o, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  o.overrides_json = R"({"fine": {"posmap_res": 100}})";
  EXPECT_EQ(skirt_train(ctx_, ds_, &o, &a), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("posmap_res"), std::string::npos);
  o.overrides_json = kTiny;
  std::string stage;
  o.user = &stage;
  o.progress = [](const char* st, double f, const char* msg, void* user) {
    *static_cast<std::string*>(user) = st;
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0 + 1e-9);
    EXPECT_NE(std::strstr(msg, "loss"), nullptr) << msg;
    return 1;
  };
  EXPECT_EQ(skirt_train(ctx_, ds_, &o, &a), SKIRT_ERROR_CANCELLED);
  EXPECT_EQ(a, nullptr);
  EXPECT_TRUE(stage == "coarse" || stage == "fine") << stage;
}

TEST_F(CapiAvatar, CheckpointsAndResume) {
  skirt_train_options o;
  skirt_train_options_init(&o);
  o.overrides_json = kTiny;
  o.method = "pop";  // no coarse stage: the quickest run
  const std::string ck = (dir_ / "ck").string();
  o.checkpoint_dir = ck.c_str();
  skirt_avatar* a = nullptr;
  ASSERT_EQ(skirt_train(ctx_, ds_, &o, &a), SKIRT_OK) << skirt_context_last_error(ctx_);
  skirt_avatar_destroy(a);
  ASSERT_TRUE(fs::exists(ck));
  EXPECT_FALSE(fs::is_empty(ck));
  // Resuming a finished run: no further steps, so no progress reports.
  int calls = 0;
  o.user = &calls;
  o.progress = [](const char*, double, const char*, void* user) {
    ++*static_cast<int*>(user);
    return 0;
  };
  ASSERT_EQ(skirt_train(ctx_, ds_, &o, &a), SKIRT_OK) << skirt_context_last_error(ctx_);
  EXPECT_EQ(calls, 0);
  skirt_avatar_destroy(a);
  o.resume = 0;  // starting over reports every step
  ASSERT_EQ(skirt_train(ctx_, ds_, &o, &a), SKIRT_OK) << skirt_context_last_error(ctx_);
  EXPECT_GT(calls, 0);
  skirt_avatar_destroy(a);
}

TEST_F(CapiAvatar, AnimateHostBuffers) {
  ASSERT_GT(N_, 100);
  const std::vector<float> pose = test_pose();
  const size_t n = size_t(N_) * 3;
  std::vector<float> pts(n), nrm(n);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  float lo = 1e9f, hi = -1e9f;
  for (size_t i = 0; i < n; ++i) ASSERT_TRUE(std::isfinite(pts[i]) && std::isfinite(nrm[i]));
  for (size_t i = 1; i < n; i += 3) lo = std::min(lo, pts[i]), hi = std::max(hi, pts[i]);
  EXPECT_GT(hi - lo, 1.2f);  // a 1.7 m body
  EXPECT_LT(hi - lo, 2.2f);
  for (int i = 0; i < N_; ++i) ASSERT_NEAR(std::hypot(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]), 1.0, 1e-3);

  // Two frames with a translation; NULL body rebuilds the avatar's own (procedural) body.
  std::vector<float> poses2(pose);
  poses2.insert(poses2.end(), pose.begin(), pose.end());
  const float trans2[6] = {0, 0, 0, 0.5f, 0, 0};
  std::vector<float> p2(2 * n), n2(2 * n);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, nullptr, poses2.data(), trans2, 2, p2.data(), n2.data(), 2 * n),
            SKIRT_OK)
      << skirt_context_last_error(ctx_);
  for (size_t i = 0; i < n; ++i) ASSERT_NEAR(p2[i], pts[i], 1e-4);
  for (size_t i = 0; i < n; i += 3) ASSERT_NEAR(p2[n + i] - p2[i], 0.5f, 1e-4);

  EXPECT_EQ(skirt_avatar_animate(nullptr, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate(ctx_, nullptr, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, nullptr, nullptr, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, nullptr, nrm.data(), n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nullptr, n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 0, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n - 1),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, poses2.data(), nullptr, 2, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_SIZE);
}

TEST_F(CapiAvatar, AnimateUpsampled) {
  skirt_upsample_options_init(nullptr);
  skirt_upsample_options o;
  skirt_upsample_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_EQ(o.loops, 1);
  o.loops = 2, o.samples = 30;
  int32_t M = 0;
  ASSERT_EQ(skirt_avatar_upsampled_max_points(avatar_, &o, &M), SKIRT_OK);
  EXPECT_EQ(M, N_ + 30 + 15);
  const std::vector<float> pose = test_pose();
  std::vector<float> poses2(pose);
  poses2.insert(poses2.end(), pose.begin(), pose.end());
  const size_t cap = 2 * size_t(M) * 3;
  std::vector<float> pts(cap, -7.f), nrm(cap, -7.f), base(size_t(N_) * 3), bn(base.size());
  int32_t counts[2] = {0, 0};
  ASSERT_EQ(skirt_avatar_animate_upsampled(ctx_, avatar_, body_, poses2.data(), nullptr, 2, &o, pts.data(), nrm.data(),
                                           cap, counts),
            SKIRT_OK)
      << skirt_context_last_error(ctx_);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, base.data(), bn.data(), base.size()),
            SKIRT_OK);
  for (int f = 0; f < 2; ++f) {
    EXPECT_GT(counts[f], N_);
    EXPECT_LE(counts[f], M);
    const float* p = pts.data() + size_t(f) * M * 3;
    for (size_t i = 0; i < base.size(); ++i) ASSERT_EQ(p[i], base[i]);                    // own points first
    for (size_t i = size_t(counts[f]) * 3; i < size_t(M) * 3; ++i) ASSERT_EQ(p[i], 0.f);  // the slot's rest
    for (int i = N_; i < counts[f]; ++i) ASSERT_TRUE(std::isfinite(p[3 * i]));
  }
  // Same pose, different seeds per frame: each loop adds its fixed count (30, then 15) unless its samples
  // left no point above the radius threshold, when the next loop has nothing to add.
  for (int f = 0; f < 2; ++f) EXPECT_TRUE(counts[f] == N_ + 30 || counts[f] == N_ + 45) << counts[f];
  skirt_metrics m;
  skirt_metrics_init(&m);
  ASSERT_EQ(skirt_avatar_evaluate_upsampled(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &o, &m), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_GT(m.cd, 0.0);
  EXPECT_EQ(m.frames, 1);
  // Errors: capacity, NULLs, bad options.
  EXPECT_EQ(skirt_avatar_animate_upsampled(ctx_, avatar_, body_, poses2.data(), nullptr, 2, &o, pts.data(), nrm.data(),
                                           cap - 1, counts),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_avatar_animate_upsampled(ctx_, avatar_, body_, poses2.data(), nullptr, 2, &o, pts.data(), nrm.data(),
                                           cap, nullptr),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_upsampled_max_points(nullptr, &o, &M), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_upsampled_max_points(avatar_, &o, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  o.loops = 9;
  EXPECT_EQ(skirt_avatar_upsampled_max_points(avatar_, &o, &M), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_upsampled(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &o, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  o.loops = 1, o.struct_size = 2;
  EXPECT_EQ(skirt_avatar_upsampled_max_points(avatar_, &o, &M), SKIRT_ERROR_INVALID_ARGUMENT);
  // NULL options: the defaults (one loop, the reference's ratio).
  ASSERT_EQ(skirt_avatar_upsampled_max_points(avatar_, nullptr, &M), SKIRT_OK);
  EXPECT_EQ(M, N_ + std::max(1, int(std::lround(N_ * 5000.0 / 47911.0))));
}

TEST_F(CapiAvatar, NanPosesAreInvalidValues) {
  std::vector<float> pose = test_pose();
  const size_t n = size_t(N_) * 3;
  std::vector<float> pts(n, 7.f), nrm(n);
  pose[30] = std::nanf("");
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_VALUE);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("NaN"), std::string::npos)
      << skirt_context_last_error(ctx_);
  EXPECT_EQ(pts[0], 7.f);  // nothing written on failure
  pose[30] = INFINITY;
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, nullptr, pose.data(), nullptr, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_VALUE);
  pose[30] = 0;
  const float trans[3] = {0, NAN, 0};
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), trans, 1, pts.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_VALUE);
  // The avatar still animates after the failures.
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, pts.data(), nrm.data(), n), SKIRT_OK);
}

// The avatar's cached animator is keyed by handle serials, not addresses: a new body handle (often at
// the freed one's address) must not reuse the animator built for the old one. A taller procedural body
// has another UV atlas, so a rebuilt animator refuses it; a stale one would animate the old body.
TEST_F(CapiAvatar, NewBodyHandleIsNotMistakenForAFreedOne) {
  const std::vector<float> pose = test_pose();
  const size_t n = size_t(N_) * 3;
  std::vector<float> a(n), nrm(n);
  skirt_body* first = nullptr;
  ASSERT_EQ(skirt_body_create_procedural(nullptr, &first), SKIRT_OK);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, first, pose.data(), nullptr, 1, a.data(), nrm.data(), n), SKIRT_OK);
  skirt_body_destroy(first);
  skirt_procedural_options po;
  skirt_procedural_options_init(&po);
  po.height = 1.9f;
  skirt_body* second = nullptr;
  ASSERT_EQ(skirt_body_create_procedural(&po, &second), SKIRT_OK);
  EXPECT_EQ(skirt_avatar_animate(ctx_, avatar_, second, pose.data(), nullptr, 1, a.data(), nrm.data(), n),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("does not match the avatar"), std::string::npos);
  skirt_body_destroy(second);
}

TEST_F(CapiAvatar, AnimateIntoCallerClMem) {
  const std::vector<float> pose = test_pose();
  const size_t n = size_t(N_) * 3;
  std::vector<float> want_p(n), want_n(n);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, want_p.data(), want_n.data(), n),
            SKIRT_OK);
  void *clc = nullptr, *clq = nullptr;
  ASSERT_EQ(skirt_context_cl_handles(ctx_, &clc, &clq), SKIRT_OK);
  cl_int err = 0;
  cl_mem mp = clCreateBuffer(static_cast<cl_context>(clc), CL_MEM_READ_WRITE, n * 4, nullptr, &err);
  ASSERT_EQ(err, CL_SUCCESS);
  cl_mem mn = clCreateBuffer(static_cast<cl_context>(clc), CL_MEM_READ_WRITE, n * 4, nullptr, &err);
  ASSERT_EQ(err, CL_SUCCESS);
  cl_mem tiny = clCreateBuffer(static_cast<cl_context>(clc), CL_MEM_READ_WRITE, 16, nullptr, &err);
  ASSERT_EQ(err, CL_SUCCESS);
  ASSERT_EQ(skirt_avatar_animate_cl(ctx_, avatar_, body_, pose.data(), nullptr, 1, mp, mn), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  std::vector<float> got_p(n), got_n(n);
  ASSERT_EQ(
      clEnqueueReadBuffer(static_cast<cl_command_queue>(clq), mp, CL_TRUE, 0, n * 4, got_p.data(), 0, nullptr, nullptr),
      CL_SUCCESS);
  ASSERT_EQ(
      clEnqueueReadBuffer(static_cast<cl_command_queue>(clq), mn, CL_TRUE, 0, n * 4, got_n.data(), 0, nullptr, nullptr),
      CL_SUCCESS);
  EXPECT_EQ(got_p, want_p);
  EXPECT_EQ(got_n, want_n);
  EXPECT_EQ(skirt_avatar_animate_cl(ctx_, avatar_, body_, pose.data(), nullptr, 1, tiny, mn), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_avatar_animate_cl(ctx_, avatar_, body_, pose.data(), nullptr, 1, nullptr, mn),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate_cl(nullptr, avatar_, body_, pose.data(), nullptr, 1, mp, mn),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_animate_cl(ctx_, avatar_, body_, pose.data(), nullptr, 0, mp, mn), SKIRT_ERROR_INVALID_SIZE);
  std::vector<float> bad(pose);
  bad[3] = std::nanf("");
  EXPECT_EQ(skirt_avatar_animate_cl(ctx_, avatar_, body_, bad.data(), nullptr, 1, mp, mn), SKIRT_ERROR_INVALID_VALUE);
  // Buffers of another cl_context are refused.
  skirt_context* other = nullptr;
  ASSERT_EQ(skirt_context_create(nullptr, &other), SKIRT_OK);
  EXPECT_EQ(skirt_avatar_animate_cl(other, avatar_, body_, pose.data(), nullptr, 1, mp, mn),
            SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_context_destroy(other);
  clReleaseMemObject(mp);
  clReleaseMemObject(mn);
  clReleaseMemObject(tiny);
}

TEST_F(CapiAvatar, BodyAndCounts) {
  skirt_body* b = nullptr;
  ASSERT_EQ(skirt_avatar_body(avatar_, &b), SKIRT_OK) << skirt_last_error();
  int32_t v0 = 0, v1 = 0, j = 0;
  EXPECT_EQ(skirt_body_info(b, &v1, &j, nullptr), SKIRT_OK);
  EXPECT_EQ(skirt_body_info(body_, &v0, nullptr, nullptr), SKIRT_OK);
  EXPECT_EQ(v1, v0);
  EXPECT_EQ(j, 24);
  skirt_body_destroy(b);
  EXPECT_EQ(skirt_avatar_body(nullptr, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_body(avatar_, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  int32_t n = 0;
  EXPECT_EQ(skirt_avatar_num_points(nullptr, &n), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_num_points(avatar_, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_avatar_destroy(nullptr);
}

TEST_F(CapiAvatar, SaveLoadRoundTrip) {
  const fs::path path = dir_ / "a.skirt";
  ASSERT_EQ(skirt_avatar_save(avatar_, path.string().c_str()), SKIRT_OK) << skirt_last_error();
  skirt_avatar* b = nullptr;
  ASSERT_EQ(skirt_avatar_load(path.string().c_str(), &b), SKIRT_OK) << skirt_last_error();
  int32_t nb = 0;
  ASSERT_EQ(skirt_avatar_num_points(b, &nb), SKIRT_OK);
  EXPECT_EQ(nb, N_);
  const std::vector<float> pose = test_pose();
  const size_t n = size_t(N_) * 3;
  std::vector<float> p1(n), n1(n), p2(n), n2(n);
  ASSERT_EQ(skirt_avatar_animate(ctx_, avatar_, body_, pose.data(), nullptr, 1, p1.data(), n1.data(), n), SKIRT_OK);
  ASSERT_EQ(skirt_avatar_animate(ctx_, b, nullptr, pose.data(), nullptr, 1, p2.data(), n2.data(), n), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  for (size_t i = 0; i < n; ++i) ASSERT_NEAR(p1[i], p2[i], 1e-5);
  skirt_avatar_destroy(b);
  EXPECT_EQ(skirt_avatar_save(nullptr, path.string().c_str()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_save(avatar_, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  const std::string unwritable = (dir_ / "no" / "such" / "dir" / "a.skirt").string();
  EXPECT_EQ(skirt_avatar_save(avatar_, unwritable.c_str()), SKIRT_ERROR_IO);
  EXPECT_EQ(skirt_avatar_load(nullptr, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_load(path.string().c_str(), nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiAvatar, DamagedTruncatedAndNewerFiles) {
  const fs::path path = dir_ / "b.skirt";
  ASSERT_EQ(skirt_avatar_save(avatar_, path.string().c_str()), SKIRT_OK);
  const std::string raw = slurp(path);
  ASSERT_GT(raw.size(), 64u);
  EXPECT_EQ(load(dir_ / "missing.skirt"), SKIRT_ERROR_IO);

  std::string bad = raw;
  bad[bad.size() / 2] ^= 0x5a;
  spit(dir_ / "flipped.skirt", bad);
  EXPECT_EQ(load(dir_ / "flipped.skirt"), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("damaged"), std::string::npos) << skirt_last_error();

  spit(dir_ / "truncated.skirt", raw.substr(0, raw.size() / 3));
  EXPECT_EQ(load(dir_ / "truncated.skirt"), SKIRT_ERROR_FORMAT);
  spit(dir_ / "tiny.skirt", raw.substr(0, 6));
  EXPECT_EQ(load(dir_ / "tiny.skirt"), SKIRT_ERROR_FORMAT);
  spit(dir_ / "other.skirt", "PLYFILE!" + raw.substr(8));
  EXPECT_EQ(load(dir_ / "other.skirt"), SKIRT_ERROR_FORMAT);

  std::string newer = raw;  // the format version follows the 8-byte magic (little-endian uint32)
  newer[8] = 99, newer[9] = newer[10] = newer[11] = 0;
  spit(dir_ / "newer.skirt", newer);
  EXPECT_EQ(load(dir_ / "newer.skirt"), SKIRT_ERROR_VERSION);
  EXPECT_NE(std::string(skirt_last_error()).find("newer"), std::string::npos) << skirt_last_error();
}

TEST_F(CapiAvatar, EvaluateAndMetrics) {
  skirt_metrics_init(nullptr);
  skirt_metrics m;
  skirt_metrics_init(&m);
  EXPECT_EQ(m.struct_size, sizeof m);
  ASSERT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &m), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_EQ(m.frames, 1);
  EXPECT_GT(m.cd, 0.0);
  EXPECT_LT(m.cd, 0.05);
  EXPECT_NEAR(m.cd, m.s2m + m.m2s, 1e-9 + 1e-6 * m.cd);
  EXPECT_GT(m.nml, 0.0);
  EXPECT_GT(m.radius_mean, 0.0);
  skirt_metrics tr;
  skirt_metrics_init(&tr);
  ASSERT_EQ(skirt_avatar_evaluate(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TRAIN, &tr), SKIRT_OK);
  EXPECT_EQ(tr.frames, 2);
  EXPECT_EQ(skirt_avatar_evaluate(nullptr, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate(ctx_, nullptr, body_, ds_, SKIRT_SPLIT_TEST, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, nullptr, SKIRT_SPLIT_TEST, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, ds_, static_cast<skirt_split>(2), &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  m.struct_size = 4;
  EXPECT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &m), SKIRT_ERROR_INVALID_ARGUMENT);

  // Metrics of a scan against itself are zero; a shifted copy is not.
  size_t c = 0;
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TEST, 0, nullptr, nullptr, 0, &c), SKIRT_OK);
  std::vector<float> p(c * 3), q(c * 3);
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TEST, 0, p.data(), q.data(), p.size(), &c), SKIRT_OK);
  skirt_metrics_init(&m);
  ASSERT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), c, p.data(), q.data(), c, &m), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_NEAR(m.cd, 0.0, 1e-10);
  EXPECT_NEAR(m.nml, 0.0, 1e-6);
  EXPECT_EQ(m.frames, 1);
  EXPECT_GT(m.radius_mean, 0.0);
  std::vector<float> shifted(p);
  for (size_t i = 2; i < shifted.size(); i += 3) shifted[i] += 0.01f;
  ASSERT_EQ(skirt_metrics_compute(ctx_, shifted.data(), q.data(), c, p.data(), q.data(), c, &m), SKIRT_OK);
  EXPECT_GT(m.cd, 1e-5);
  EXPECT_EQ(skirt_metrics_compute(nullptr, p.data(), q.data(), c, p.data(), q.data(), c, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, nullptr, q.data(), c, p.data(), q.data(), c, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), nullptr, c, p.data(), q.data(), c, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), c, nullptr, q.data(), c, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), c, p.data(), nullptr, c, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), c, p.data(), q.data(), c, nullptr),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), 0, p.data(), q.data(), c, &m), SKIRT_ERROR_INVALID_SIZE);
  m.struct_size = 0;
  EXPECT_EQ(skirt_metrics_compute(ctx_, p.data(), q.data(), c, p.data(), q.data(), c, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
}

// The metrics by body region: the whole split's CD and NML equal evaluate()'s, the shares sum to 1,
// every point lands in one region, and the bare legs under the short skirt are a region of their own.
TEST_F(CapiAvatar, EvaluateRegionsSplitsTheMetrics) {
  skirt_metrics m;
  skirt_metrics_init(&m);
  ASSERT_EQ(skirt_avatar_evaluate(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &m), SKIRT_OK);
  skirt_region_metrics r;
  skirt_region_metrics_init(&r);
  ASSERT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &r), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_EQ(r.frames, m.frames);
  EXPECT_NEAR(r.cd, m.cd, 2e-3 * m.cd);
  EXPECT_NEAR(r.nml, m.nml, 2e-3 * m.nml);
  double share = 0;
  int64_t scan = 0, pred = 0;
  for (int k = 0; k < SKIRT_REGION_COUNT; ++k) {
    share += r.cd_share[k];
    scan += r.scan_points[k], pred += r.pred_points[k];
    EXPECT_GE(r.s2m[k], 0.0);
    EXPECT_GE(r.m2s[k], 0.0);
    EXPECT_GE(r.cd_share[k], 0.0);
    EXPECT_GE(r.weight_distance[k], 0.0);
    EXPECT_LE(r.weight_distance[k], 1.0 + 1e-6);
    EXPECT_GE(r.leg_blend[k], 0.0);
    EXPECT_LE(r.leg_blend[k], 1.0);
    ASSERT_NE(skirt_region_name(k), nullptr);
  }
  // A trained avatar's weights are not the body's everywhere (this tiny one's are near uniform: every
  // point reaches the leg-blend floor, 4 leg joints of 22 at ~0.045 each).
  EXPECT_GT(r.weight_distance[SKIRT_REGION_LOWER_LEGS] + r.weight_distance[SKIRT_REGION_UPPER_LEGS], 0.0);
  // A struct from a build before the weight columns still gets the metrics, and nothing past its size.
  skirt_region_metrics old;
  skirt_region_metrics_init(&old);
  old.struct_size = static_cast<uint32_t>(offsetof(skirt_region_metrics, weight_distance));
  old.weight_distance[0] = -7.0;
  ASSERT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &old), SKIRT_OK);
  EXPECT_EQ(old.cd, r.cd);
  EXPECT_EQ(old.weight_distance[0], -7.0);
  EXPECT_NEAR(share, 1.0, 1e-9);
  EXPECT_EQ(pred, int64_t(N_) * r.frames);
  int32_t frames = 0;
  ASSERT_EQ(skirt_dataset_frame_count(ds_, SKIRT_SPLIT_TEST, &frames), SKIRT_OK);
  int64_t scan_total = 0;
  for (int32_t f = 0; f < frames; ++f) {
    size_t n = 0;
    ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TEST, f, nullptr, nullptr, 0, &n), SKIRT_OK);
    scan_total += static_cast<int64_t>(n);
  }
  EXPECT_EQ(scan, scan_total);
  EXPECT_GT(r.scan_points[SKIRT_REGION_LOWER_LEGS], 0);
  EXPECT_GT(r.scan_points[SKIRT_REGION_TORSO], 0);
  EXPECT_STREQ(skirt_region_name(SKIRT_REGION_UPPER_LEGS), "upper_legs");
  EXPECT_EQ(skirt_region_name(-1), nullptr);
  EXPECT_EQ(skirt_region_name(SKIRT_REGION_COUNT), nullptr);
  // Misuse: NULLs, a struct from an older or unknown build, a split that does not exist.
  EXPECT_EQ(skirt_avatar_evaluate_regions(nullptr, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &r),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_regions(ctx_, nullptr, body_, ds_, SKIRT_SPLIT_TEST, &r),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, nullptr, SKIRT_SPLIT_TEST, &r),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, nullptr),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, ds_, static_cast<skirt_split>(7), &r),
            SKIRT_ERROR_INVALID_ARGUMENT);
  r.struct_size = 8;
  EXPECT_EQ(skirt_avatar_evaluate_regions(ctx_, avatar_, body_, ds_, SKIRT_SPLIT_TEST, &r),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_context_last_error(ctx_), "skirt_region_metrics"), nullptr)
      << skirt_context_last_error(ctx_);
}
