// test_capi_misuse.cpp: the C API under the misuse an outside run found (issue 16, item 6), linked like a
// host application: contexts created on several threads at once (in fresh processes, where the first
// OpenCL enumeration happens), NaN metrics inputs, out-of-range enum integers, absurd synthesis sizes,
// out-of-range JSON numbers in overrides, dataset folders that once passed silently (a fractional joint
// count, wrongly typed params, a duplicated frame, a 3e38 m coordinate), and has_normals of an empty PLY.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "file_bytes.hpp"
#include "raw_enums.h"
#include "skirt.h"

namespace fs = std::filesystem;

namespace {

using skirt::test::slurp;
using skirt::test::spit;

// Runs this test binary again with only `test` and SKIRT_MISUSE_CHILD=1, killed after `seconds`;
// returns "ok" or why not. A fresh process is the point: the first enumeration is the racy one.
std::string run_child(const std::string& test, unsigned seconds) {
  const pid_t pid = ::fork();
  if (pid < 0) return "fork failed";
  if (pid == 0) {
    ::setenv("SKIRT_MISUSE_CHILD", "1", 1);
    ::alarm(seconds);  // survives exec: the child is killed by SIGALRM when it overruns
    const std::string filter = "--gtest_filter=" + test;
    ::execl("/proc/self/exe", "child", filter.c_str(), "--gtest_brief=1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
  }
  if (WIFEXITED(status)) return WEXITSTATUS(status) == 0 ? "ok" : "exit " + std::to_string(WEXITSTATUS(status));
  return "signal " + std::to_string(WTERMSIG(status)) + (WTERMSIG(status) == SIGALRM ? " (timed out)" : "");
}

bool is_child() { return std::getenv("SKIRT_MISUSE_CHILD") != nullptr; }

// The child's part: four threads released together, each creating (and destroying) a context.
TEST(CapiThreads, ChildCreatesContextsAtOnce) {
  if (!is_child()) GTEST_SKIP() << "runs in the fresh processes of CapiThreads.ContextsOnSeveralThreadsAtOnce";
  constexpr int kThreads = 4;
  std::atomic<int> ready{0};
  std::vector<skirt_status> status(kThreads, SKIRT_ERROR_INTERNAL);
  std::vector<std::string> message(kThreads);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      ++ready;
      while (ready.load() < kThreads) {
      }
      skirt_context* c = nullptr;
      status[t] = skirt_context_create(nullptr, &c);
      if (status[t] != SKIRT_OK) message[t] = skirt_last_error();
      skirt_context_destroy(c);
    });
  for (auto& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) EXPECT_EQ(status[t], SKIRT_OK) << "thread " << t << ": " << message[t];
}

// Once crashed in most fresh processes, or gave a spurious "no OpenCL platform found".
TEST(CapiThreads, ContextsOnSeveralThreadsAtOnce) {
  if (is_child()) GTEST_SKIP();
  for (int run = 0; run < 6; ++run)
    EXPECT_EQ(run_child("CapiThreads.ChildCreatesContextsAtOnce", 120), "ok") << "fresh process " << run;
}

// The header promises SKIRT_ERROR_INVALID_VALUE for NaN/Inf; the kernels once read out of bounds instead.
TEST(CapiMisuse, MetricsWithANonFiniteCoordinateAreInvalidValue) {
  if (is_child()) GTEST_SKIP();
  skirt_context* ctx = nullptr;
  ASSERT_EQ(skirt_context_create(nullptr, &ctx), SKIRT_OK) << skirt_last_error();
  std::vector<float> p(3 * 50), n(3 * 50, 0.f), s(3 * 60), sn(3 * 60, 0.f);
  for (size_t i = 0; i < p.size(); ++i) p[i] = std::sin(0.37f * i);
  for (size_t i = 0; i < s.size(); ++i) s[i] = std::cos(0.23f * i);
  for (size_t i = 2; i < n.size(); i += 3) n[i] = 1.f;
  for (size_t i = 2; i < sn.size(); i += 3) sn[i] = 1.f;
  skirt_metrics m;
  skirt_metrics_init(&m);
  ASSERT_EQ(skirt_metrics_compute(ctx, p.data(), n.data(), 50, s.data(), sn.data(), 60, &m), SKIRT_OK);
  for (const float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    std::vector<float> q = p;
    q[3 * 17 + 1] = bad;
    EXPECT_EQ(skirt_metrics_compute(ctx, q.data(), n.data(), 50, s.data(), sn.data(), 60, &m),
              SKIRT_ERROR_INVALID_VALUE);
    EXPECT_NE(std::string(skirt_context_last_error(ctx)).find("pred_points[52]"), std::string::npos)
        << skirt_context_last_error(ctx);
    std::vector<float> t = sn;
    t[4] = bad;
    EXPECT_EQ(skirt_metrics_compute(ctx, p.data(), n.data(), 50, s.data(), t.data(), 60, &m),
              SKIRT_ERROR_INVALID_VALUE);
  }
  skirt_context_destroy(ctx);
}

TEST(CapiMisuse, OutOfRangeJsonNumbersInOverridesAreInvalidArgument) {
  if (is_child()) GTEST_SKIP();
  skirt_train_options o;
  skirt_train_options_init(&o);
  size_t need = 0;
  for (const char* bad : {R"({"optim": {"lr_network": 1e999}})", R"({"fine": {"epochs": 1e300}})", R"({"batch": 2.5})",
                          R"({"fine": {"width": 1048576}})"}) {
    o.overrides_json = bad;
    EXPECT_EQ(skirt_config_json(&o, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT) << bad;
    EXPECT_EQ(std::string(skirt_last_error()).find("internal"), std::string::npos) << skirt_last_error();
  }
}

TEST(CapiMisuse, EnumIntegersOutOfRangeAreRefused) {
  if (is_child()) GTEST_SKIP();
  skirt_context_options co;
  skirt_context_options_init(&co);
  const int32_t bad_type = 99;
  std::memcpy(&co.device_type, &bad_type, sizeof bad_type);  // what a C caller can pass
  skirt_context* c = nullptr;
  EXPECT_EQ(skirt_context_create(&co, &c), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_last_error()).find("99"), std::string::npos) << skirt_last_error();
  // An unknown status (any integer a C caller passes) is checked in ctest_capi.c: C++ cannot form one
  // without undefined behaviour.
}

// INT32_MAX train frames once built 2^31 frames of motion before any check.
TEST(CapiMisuse, ChildHugeSynthesisSizesAreRefusedFirst) {
  if (!is_child()) GTEST_SKIP() << "runs in a time-limited child of CapiMisuse.HugeSynthesisSizesAreRefusedFirst";
  skirt_context* ctx = nullptr;
  ASSERT_EQ(skirt_context_create(nullptr, &ctx), SKIRT_OK) << skirt_last_error();
  const std::string dir = (fs::temp_directory_path() / ("skirt_misuse_huge_" + std::to_string(::getpid()))).string();
  for (int which = 0; which < 3; ++which) {
    skirt_synth_options o;
    skirt_synth_options_init(&o);
    (which == 0 ? o.train_frames : which == 1 ? o.test_frames : o.scan_points) = INT32_MAX;
    skirt_dataset* ds = nullptr;
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(skirt_dataset_synthesize(ctx, dir.c_str(), &o, &ds), SKIRT_ERROR_INVALID_ARGUMENT)
        << which << ": " << skirt_context_last_error(ctx);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0) << which;
    EXPECT_EQ(ds, nullptr);
  }
  EXPECT_FALSE(fs::exists(dir)) << "nothing may be written before the sizes are checked";
  skirt_context_destroy(ctx);
}

TEST(CapiMisuse, HugeSynthesisSizesAreRefusedFirst) {
  if (is_child()) GTEST_SKIP();
  EXPECT_EQ(run_child("CapiMisuse.ChildHugeSynthesisSizesAreRefusedFirst", 60), "ok");
}

TEST(CapiMisuse, PlyHasNormalsOfAnEmptyCloudComesFromTheHeader) {
  if (is_child()) GTEST_SKIP();
  const fs::path p = fs::temp_directory_path() / ("skirt_misuse_empty_" + std::to_string(::getpid()) + ".ply");
  spit(p,
       "ply\rformat ascii 1.0\relement vertex 0\rproperty float x\rproperty float y\rproperty float z\r"
       "property float nx\rproperty float ny\rproperty float nz\rend_header\r");
  size_t count = 99;
  int32_t has_normals = -1;
  EXPECT_EQ(skirt_ply_read(p.string().c_str(), nullptr, nullptr, 0, &count, &has_normals), SKIRT_OK)
      << skirt_last_error();
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(has_normals, 1);
  fs::remove(p);
}

// Dataset folders: one synthesised once, then damaged copies.
class CapiDatasetChecks : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (is_child()) return;
    dir_ = fs::temp_directory_path() / ("skirt_misuse_dataset_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
    skirt_synth_options o;
    skirt_synth_options_init(&o);
    o.outfit = "short_skirt";
    o.train_frames = 2;
    o.test_frames = 1;
    o.scan_points = 1000;
    o.use_bvh = 0;
    folder_ = dir_ / "tiny";
    ASSERT_EQ(skirt_dataset_synthesize(ctx_, folder_.string().c_str(), &o, &ds_), SKIRT_OK)
        << skirt_context_last_error(ctx_);
  }
  static void TearDownTestSuite() {
    skirt_dataset_destroy(ds_);
    skirt_context_destroy(ctx_);
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  void SetUp() override {
    if (is_child()) GTEST_SKIP();
  }
  static fs::path copy(const std::string& name) {
    const fs::path p = dir_ / name;
    fs::remove_all(p);
    fs::copy(folder_, p, fs::copy_options::recursive);
    return p;
  }
  static void edit_subject(const fs::path& p, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = nlohmann::json::parse(slurp(p / "subject.json"));
    edit(j);
    spit(p / "subject.json", j.dump(2));
  }
  // Opens the folder, expecting `status` and a message holding every part.
  static void expect_refused(const fs::path& p, skirt_status status, std::initializer_list<std::string> parts) {
    skirt_dataset* d = nullptr;
    EXPECT_EQ(skirt_dataset_open(p.string().c_str(), &d), status) << skirt_last_error();
    EXPECT_EQ(d, nullptr);
    skirt_dataset_destroy(d);
    for (const auto& part : parts)
      EXPECT_NE(std::string(skirt_last_error()).find(part), std::string::npos) << skirt_last_error();
  }
  static skirt_context* ctx_;
  static skirt_dataset* ds_;
  static fs::path dir_, folder_;
};
skirt_context* CapiDatasetChecks::ctx_ = nullptr;
skirt_dataset* CapiDatasetChecks::ds_ = nullptr;
fs::path CapiDatasetChecks::dir_, CapiDatasetChecks::folder_;

TEST_F(CapiDatasetChecks, OutOfRangeSplitIntegersAreRefused) {
  int32_t frames = -1;
  ASSERT_EQ(skirt_dataset_frame_count(ds_, SKIRT_SPLIT_TRAIN, &frames), SKIRT_OK);
  EXPECT_EQ(frames, 2);
  for (const int32_t bad : {2, -1, 7}) {
    EXPECT_EQ(raw_dataset_frame_count(ds_, bad, &frames), SKIRT_ERROR_INVALID_ARGUMENT) << bad;
    EXPECT_NE(std::string(skirt_last_error()).find("unknown split " + std::to_string(bad)), std::string::npos)
        << skirt_last_error();
    size_t count = 0;
    EXPECT_EQ(raw_dataset_scan(ds_, bad, 0, nullptr, nullptr, 0, &count), SKIRT_ERROR_INVALID_ARGUMENT) << bad;
  }
}

TEST_F(CapiDatasetChecks, FractionalJointCountIsRefused) {
  const fs::path p = copy("fractional");
  edit_subject(p, [](nlohmann::json& j) { j["body_model"]["joints"] = 24.5; });
  expect_refused(p, SKIRT_ERROR_FORMAT, {"subject.json", "joints", "must be an integer", "24.5"});
}

TEST_F(CapiDatasetChecks, WronglyTypedParamsAreRefused) {
  const fs::path a = copy("params_string");
  edit_subject(a, [](nlohmann::json& j) { j["body_model"]["params"] = "tall"; });
  expect_refused(a, SKIRT_ERROR_FORMAT, {"subject.json", "params", "must be an object"});
  const fs::path b = copy("params_height");
  edit_subject(b, [](nlohmann::json& j) { j["body_model"]["params"]["height"] = nlohmann::json::array({1.7}); });
  expect_refused(b, SKIRT_ERROR_FORMAT, {"height", "must be a number"});
  const fs::path c = copy("fps_huge");
  edit_subject(c, [](nlohmann::json& j) { j["version"] = 1e300; });
  expect_refused(c, SKIRT_ERROR_FORMAT, {"version", "must be an integer"});
}

TEST_F(CapiDatasetChecks, DuplicatedFrameIsRefused) {
  const fs::path p = copy("duplicate");
  edit_subject(p, [](nlohmann::json& j) { j["splits"]["train"] = {"frame_0000", "frame_0001", "frame_0000"}; });
  expect_refused(p, SKIRT_ERROR_FORMAT, {"splits.train", "'frame_0000' is listed twice"});
}

// Once accepted, then a training failure a minute later blaming the learning rate.
TEST_F(CapiDatasetChecks, AbsurdCoordinateIsRefused) {
  const fs::path p = copy("far");
  const std::string ply = (p / "frames" / "train" / "frame_0001.ply").string();
  size_t n = 0;
  int32_t has_n = 0;
  ASSERT_EQ(skirt_ply_read(ply.c_str(), nullptr, nullptr, 0, &n, &has_n), SKIRT_OK);
  std::vector<float> pts(3 * n), nrm(3 * n);
  ASSERT_EQ(skirt_ply_read(ply.c_str(), pts.data(), nrm.data(), pts.size(), &n, &has_n), SKIRT_OK);
  pts[3 * 5 + 1] = 3e38f;
  ASSERT_EQ(skirt_ply_write(ply.c_str(), pts.data(), nrm.data(), n), SKIRT_OK);
  expect_refused(p, SKIRT_ERROR_FORMAT, {"frame_0001.ply", "vertex 5", "metres"});
}

}  // namespace
