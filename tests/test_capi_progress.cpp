// test_capi_progress.cpp: progress and cancellation through the C API: training reports one estimate
// of the whole job (stages coarse, field, fine; the fraction is the job's time share and ends at 1),
// and skirt_avatar_evaluate_ex reports frames as they are evaluated, cancels with
// SKIRT_ERROR_CANCELLED (leaving *out untouched and the context usable), and matches
// skirt_avatar_evaluate(_upsampled) in its figures; the C++ wrapper's EvaluateOptions likewise.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "skirt.hpp"

namespace fs = std::filesystem;

namespace {

const char* kTiny =
    R"({"batch": 2, "scan_points": 800, "coarse": {"query_res": 32, "epochs": 2, "code_dim": 16, "width": 32},
        "fine": {"query_res": 32, "epochs": 2, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
                 "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 10},
        "field": {"res_xy": 16, "res_z": 8}})";

struct Call {
  std::string stage, message;
  double fraction;
};

// Records every call; returns nonzero (cancel) at call number `cancel_at` (0-based; -1: never).
struct Recorder {
  std::vector<Call> calls;
  int cancel_at = -1;
  static int fn(const char* stage, double f, const char* msg, void* user) {
    auto* r = static_cast<Recorder*>(user);
    r->calls.push_back({stage, msg, f});
    return static_cast<int>(r->calls.size()) - 1 == r->cancel_at ? 1 : 0;
  }
};

class CapiProgress : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("skirt_capi_progress_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
    skirt_synth_options so;
    skirt_synth_options_init(&so);
    so.outfit = "short_skirt";
    so.train_frames = 2, so.test_frames = 5, so.scan_points = 1500, so.use_bvh = 0;
    ASSERT_EQ(skirt_dataset_synthesize(ctx_, (dir_ / "data").string().c_str(), &so, &ds_), SKIRT_OK)
        << skirt_context_last_error(ctx_);
    skirt_train_options to;
    skirt_train_options_init(&to);
    to.overrides_json = kTiny;
    to.progress = Recorder::fn;
    to.user = &train_calls_;
    ASSERT_EQ(skirt_train(ctx_, ds_, &to, &avatar_), SKIRT_OK) << skirt_context_last_error(ctx_);
  }
  static void TearDownTestSuite() {
    skirt_avatar_destroy(avatar_);
    skirt_dataset_destroy(ds_);
    skirt_context_destroy(ctx_);
    fs::remove_all(dir_);
  }
  static inline fs::path dir_;
  static inline skirt_context* ctx_ = nullptr;
  static inline skirt_dataset* ds_ = nullptr;
  static inline skirt_avatar* avatar_ = nullptr;
  static inline Recorder train_calls_;
};

TEST_F(CapiProgress, TrainingReportsOneEstimateOverAllStages) {
  const auto& c = train_calls_.calls;
  // 1 frame batch per epoch: 2 coarse steps, the field (start and end), 2 fine steps.
  ASSERT_EQ(c.size(), 6u);
  const std::vector<std::string> stages = {"coarse", "coarse", "field", "field", "fine", "fine"};
  for (size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(c[i].stage, stages[i]) << i;
    EXPECT_GE(c[i].fraction, 0.0) << i;
    EXPECT_LE(c[i].fraction, 1.0) << i;
    EXPECT_EQ(std::strstr(c[i].message.c_str(), "eta"), nullptr) << "a second estimate: " << c[i].message;
  }
  EXPECT_NE(c[0].message.find("epoch 1/2 step 1/1 loss"), std::string::npos) << c[0].message;
  EXPECT_NE(c[2].message.find("LBS field"), std::string::npos) << c[2].message;
  // Measured from the first step on, the share grows to exactly 1 at the last step.
  EXPECT_GT(c[0].fraction, 0.0);
  EXPECT_LT(c[0].fraction, 1.0);
  EXPECT_DOUBLE_EQ(c.back().fraction, 1.0);
  EXPECT_LT(c[3].fraction, 1.0);
}

TEST_F(CapiProgress, EvaluateReportsFramesAndMatchesPlainEvaluate) {
  skirt_metrics plain, with;
  skirt_metrics_init(&plain);
  skirt_metrics_init(&with);
  ASSERT_EQ(skirt_avatar_evaluate(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &plain), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  Recorder r;
  skirt_evaluate_options o;
  skirt_evaluate_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof(o));
  EXPECT_EQ(o.upsample, nullptr);
  EXPECT_EQ(o.progress, nullptr);
  o.progress = Recorder::fn;
  o.user = &r;
  ASSERT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &with), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_EQ(with.frames, 5);
  EXPECT_DOUBLE_EQ(with.cd, plain.cd);
  EXPECT_DOUBLE_EQ(with.nml, plain.nml);
  // Loaded (0 of 5), then after each batch of the animator (4 frames), the last at 5 of 5.
  ASSERT_GE(r.calls.size(), 3u);
  EXPECT_EQ(r.calls.front().fraction, 0.0);
  EXPECT_EQ(r.calls.front().message, "frames 0/5");
  EXPECT_EQ(r.calls.back().fraction, 1.0);
  EXPECT_EQ(r.calls.back().message, "frames 5/5");
  for (size_t i = 0; i < r.calls.size(); ++i) {
    EXPECT_EQ(r.calls[i].stage, "evaluate");
    if (i) EXPECT_GT(r.calls[i].fraction, r.calls[i - 1].fraction);
  }
  // NULL options: the plain call.
  skirt_metrics none;
  skirt_metrics_init(&none);
  ASSERT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, nullptr, &none), SKIRT_OK);
  EXPECT_DOUBLE_EQ(none.cd, plain.cd);
}

TEST_F(CapiProgress, EvaluateUpsampledThroughOptions) {
  skirt_upsample_options u;
  skirt_upsample_options_init(&u);
  u.samples = 40;
  skirt_metrics plain, with;
  skirt_metrics_init(&plain);
  skirt_metrics_init(&with);
  ASSERT_EQ(skirt_avatar_evaluate_upsampled(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &u, &plain), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  Recorder r;
  skirt_evaluate_options o;
  skirt_evaluate_options_init(&o);
  o.upsample = &u;
  o.progress = Recorder::fn;
  o.user = &r;
  ASSERT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &with), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  EXPECT_DOUBLE_EQ(with.cd, plain.cd);
  EXPECT_DOUBLE_EQ(with.radius_std, plain.radius_std);
  ASSERT_FALSE(r.calls.empty());
  EXPECT_EQ(r.calls.back().fraction, 1.0);
  u.loops = 99;  // refused like skirt_avatar_evaluate_upsampled does
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &with),
            SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiProgress, EvaluateCancels) {
  for (int at : {0, 1}) {  // before the first batch, and after it
    Recorder r;
    r.cancel_at = at;
    skirt_evaluate_options o;
    skirt_evaluate_options_init(&o);
    o.progress = Recorder::fn;
    o.user = &r;
    skirt_metrics m;
    skirt_metrics_init(&m);
    m.frames = -7;
    EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &m), SKIRT_ERROR_CANCELLED)
        << at;
    EXPECT_EQ(static_cast<int>(r.calls.size()), at + 1);
    EXPECT_EQ(m.frames, -7) << "a cancelled evaluation wrote its result";
    EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("cancelled"), std::string::npos)
        << skirt_context_last_error(ctx_);
  }
  // The context and avatar stay usable.
  skirt_metrics m;
  skirt_metrics_init(&m);
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, nullptr, &m), SKIRT_OK);
  EXPECT_EQ(m.frames, 5);
}

TEST_F(CapiProgress, EvaluateOptionsChecked) {
  skirt_evaluate_options o;
  skirt_evaluate_options_init(nullptr);  // harmless
  skirt_evaluate_options_init(&o);
  skirt_metrics m;
  skirt_metrics_init(&m);
  o.struct_size = 4;  // never initialised
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("skirt_evaluate_options"), std::string::npos);
  skirt_evaluate_options_init(&o);
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, nullptr, nullptr, ds_, SKIRT_SPLIT_TEST, &o, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, nullptr, SKIRT_SPLIT_TEST, &o, &m),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_avatar_evaluate_ex(ctx_, avatar_, nullptr, ds_, SKIRT_SPLIT_TEST, &o, nullptr),
            SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiProgress, CppWrapperEvaluateOptions) {
  const std::string path = (dir_ / "a.avatar").string();
  ASSERT_EQ(skirt_avatar_save(avatar_, path.c_str()), SKIRT_OK);
  skirt::Context ctx;
  auto ds = skirt::Dataset::open((dir_ / "data").string());
  auto av = skirt::Avatar::load(path);
  Recorder r;
  skirt::EvaluateOptions o;
  o.progress = Recorder::fn;
  o.user = &r;
  const skirt::Metrics m = av.evaluate(ctx, ds, SKIRT_SPLIT_TEST, o);
  EXPECT_EQ(m.frames, 5);
  EXPECT_DOUBLE_EQ(m.cd, av.evaluate(ctx, ds, SKIRT_SPLIT_TEST).cd);
  ASSERT_FALSE(r.calls.empty());
  EXPECT_EQ(r.calls.back().message, "frames 5/5");
  r.calls.clear();
  r.cancel_at = 1;
  try {
    av.evaluate(ctx, ds, SKIRT_SPLIT_TEST, o);
    ADD_FAILURE() << "not cancelled";
  } catch (const skirt::ApiError& e) {
    EXPECT_EQ(e.status(), SKIRT_ERROR_CANCELLED);
    EXPECT_NE(std::string(e.what()).find("cancelled after 4 of 5 frames"), std::string::npos) << e.what();
  }
}

}  // namespace
