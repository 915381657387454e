// test_capi_dataset.cpp: datasets through the C API: synthesis options (NULLs, bad sizes, unknown outfit,
// cancellation), reading frames (counts, scans, poses, small buffers), and malformed folders (damaged
// subject.json, truncated or missing frame files, a joint count that does not match the body).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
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

using skirt::test::slurp;
using skirt::test::spit;

class CapiDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = fs::temp_directory_path() / ("skirt_capi_dataset_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
    skirt_synth_options o;
    skirt_synth_options_init(&o);
    o.outfit = "short_skirt";
    o.train_frames = 2;
    o.test_frames = 1;
    o.scan_points = 1500;
    o.use_bvh = 0;
    folder_ = (dir_ / "tiny").string();
    ASSERT_EQ(skirt_dataset_synthesize(ctx_, folder_.c_str(), &o, &ds_), SKIRT_OK) << skirt_context_last_error(ctx_);
  }
  static void TearDownTestSuite() {
    skirt_dataset_destroy(ds_);
    skirt_context_destroy(ctx_);
    fs::remove_all(dir_);
  }
  // A copy of the dataset folder to damage.
  static fs::path copy(const std::string& name) {
    const fs::path p = dir_ / name;
    fs::remove_all(p);
    fs::copy(folder_, p, fs::copy_options::recursive);
    return p;
  }
  static skirt_status open(const fs::path& p) {
    skirt_dataset* d = nullptr;
    const skirt_status s = skirt_dataset_open(p.string().c_str(), &d);
    EXPECT_EQ(s == SKIRT_OK, d != nullptr);
    skirt_dataset_destroy(d);
    return s;
  }
  static skirt_context* ctx_;
  static skirt_dataset* ds_;
  static fs::path dir_;
  static std::string folder_;
};
skirt_context* CapiDataset::ctx_ = nullptr;
skirt_dataset* CapiDataset::ds_ = nullptr;
fs::path CapiDataset::dir_;
std::string CapiDataset::folder_;

}  // namespace

TEST_F(CapiDataset, SynthOptionsDefaults) {
  skirt_synth_options_init(nullptr);
  skirt_synth_options o;
  skirt_synth_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_STREQ(o.outfit, "long_dress");
  EXPECT_EQ(o.train_frames, 120);
  EXPECT_EQ(o.test_frames, 40);
  EXPECT_EQ(o.use_bvh, 1);
  EXPECT_EQ(o.progress, nullptr);
}

TEST_F(CapiDataset, SynthesizeRejectsBadArguments) {
  skirt_synth_options o;
  skirt_synth_options_init(&o);
  o.train_frames = 1, o.test_frames = 1, o.scan_points = 500, o.use_bvh = 0;
  const std::string f = (dir_ / "bad").string();
  skirt_dataset* d = reinterpret_cast<skirt_dataset*>(1);
  EXPECT_EQ(skirt_dataset_synthesize(nullptr, f.c_str(), &o, &d), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, nullptr, &o, &d), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, f.c_str(), &o, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  o.train_frames = 0;
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, f.c_str(), &o, &d), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(d, nullptr);
  o.train_frames = 1;
  o.outfit = "kilt";
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, f.c_str(), &o, &d), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("kilt"), std::string::npos);
  o.outfit = "short_skirt";
  o.struct_size = 8;
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, f.c_str(), &o, &d), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiDataset, SynthesisCancelledByProgress) {
  skirt_synth_options o;
  skirt_synth_options_init(&o);
  o.outfit = "short_skirt";
  o.train_frames = 2, o.test_frames = 1, o.scan_points = 500, o.use_bvh = 0;
  double last = -1;
  o.user = &last;
  o.progress = [](const char* stage, double f, const char* msg, void* user) {
    EXPECT_STREQ(stage, "synth");
    EXPECT_NE(std::strstr(msg, "frame"), nullptr);
    *static_cast<double*>(user) = f;
    return 1;
  };
  skirt_dataset* d = nullptr;
  const std::string f = (dir_ / "cancelled").string();
  EXPECT_EQ(skirt_dataset_synthesize(ctx_, f.c_str(), &o, &d), SKIRT_ERROR_CANCELLED);
  EXPECT_EQ(d, nullptr);
  EXPECT_GT(last, 0.0);
  EXPECT_LE(last, 1.0);
}

TEST_F(CapiDataset, FramesScansAndPoses) {
  int32_t n = -1;
  ASSERT_EQ(skirt_dataset_frame_count(ds_, SKIRT_SPLIT_TRAIN, &n), SKIRT_OK);
  EXPECT_EQ(n, 2);
  ASSERT_EQ(skirt_dataset_frame_count(ds_, SKIRT_SPLIT_TEST, &n), SKIRT_OK);
  EXPECT_EQ(n, 1);
  EXPECT_EQ(skirt_dataset_frame_count(ds_, static_cast<skirt_split>(7), &n), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_frame_count(nullptr, SKIRT_SPLIT_TRAIN, &n), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_frame_count(ds_, SKIRT_SPLIT_TRAIN, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);

  size_t count = 0;
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 1, nullptr, nullptr, 0, &count), SKIRT_OK);
  ASSERT_GT(count, 500u);
  EXPECT_LE(count, 1500u);
  std::vector<float> pts(count * 3), nrm(count * 3);
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 1, pts.data(), nrm.data(), pts.size(), &count), SKIRT_OK);
  for (size_t i = 0; i < count; ++i) ASSERT_NEAR(std::hypot(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]), 1.0, 1e-3);
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 1, pts.data(), nullptr, pts.size(), &count), SKIRT_OK);
  EXPECT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 1, pts.data(), nrm.data(), pts.size() - 1, &count),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 2, nullptr, nullptr, 0, &count), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TEST, -1, nullptr, nullptr, 0, &count), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TEST, 0, nullptr, nullptr, 0, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_scan(nullptr, SKIRT_SPLIT_TEST, 0, nullptr, nullptr, 0, &count),
            SKIRT_ERROR_INVALID_ARGUMENT);

  std::vector<float> pose(72, std::nanf(""));
  float trans[3] = {NAN, NAN, NAN};
  ASSERT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 0, pose.data(), pose.size(), trans), SKIRT_OK);
  for (float v : pose) EXPECT_TRUE(std::isfinite(v));
  for (float v : trans) EXPECT_TRUE(std::isfinite(v));
  EXPECT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 0, pose.data(), 71, trans), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 0, nullptr, 72, trans), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 0, pose.data(), 72, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_pose(ds_, SKIRT_SPLIT_TEST, 1, pose.data(), 72, trans), SKIRT_ERROR_INVALID_ARGUMENT);
  int32_t joints = 0;
  ASSERT_EQ(skirt_dataset_joint_count(ds_, &joints), SKIRT_OK);
  EXPECT_EQ(joints, 24);  // the procedural body: a pose is 72 floats
  EXPECT_EQ(skirt_dataset_joint_count(nullptr, &joints), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_joint_count(ds_, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_dataset_destroy(nullptr);
}

TEST_F(CapiDataset, ReopenedFolderHasTheSameFrames) {
  skirt_dataset* d = nullptr;
  ASSERT_EQ(skirt_dataset_open(folder_.c_str(), &d), SKIRT_OK) << skirt_last_error();
  size_t a = 0, b = 0;
  ASSERT_EQ(skirt_dataset_scan(d, SKIRT_SPLIT_TRAIN, 0, nullptr, nullptr, 0, &a), SKIRT_OK);
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 0, nullptr, nullptr, 0, &b), SKIRT_OK);
  EXPECT_EQ(a, b);
  std::vector<float> p1(a * 3), p2(b * 3);
  ASSERT_EQ(skirt_dataset_scan(d, SKIRT_SPLIT_TRAIN, 0, p1.data(), nullptr, p1.size(), &a), SKIRT_OK);
  ASSERT_EQ(skirt_dataset_scan(ds_, SKIRT_SPLIT_TRAIN, 0, p2.data(), nullptr, p2.size(), &b), SKIRT_OK);
  EXPECT_EQ(p1, p2);
  skirt_dataset_destroy(d);
  EXPECT_EQ(skirt_dataset_open(nullptr, &d), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_dataset_open(folder_.c_str(), nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiDataset, MalformedFolders) {
  const skirt_status missing = open(dir_ / "no-such-folder");
  EXPECT_TRUE(missing == SKIRT_ERROR_IO || missing == SKIRT_ERROR_FORMAT) << missing;
  fs::create_directories(dir_ / "empty");
  const skirt_status empty = open(dir_ / "empty");
  EXPECT_TRUE(empty == SKIRT_ERROR_IO || empty == SKIRT_ERROR_FORMAT) << empty;

  fs::path p = copy("bad_json");
  spit(p / "subject.json", "{ \"format\": ");
  EXPECT_EQ(open(p), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("subject.json"), std::string::npos) << skirt_last_error();

  p = copy("bad_joints");
  std::string s = slurp(p / "subject.json");
  const size_t at = s.find("\"joints\": 24");
  ASSERT_NE(at, std::string::npos);
  s.replace(at, 12, "\"joints\": 23");
  spit(p / "subject.json", s);
  EXPECT_EQ(open(p), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("joints"), std::string::npos) << skirt_last_error();

  p = copy("truncated_ply");
  const fs::path ply = p / "frames" / "train" / "frame_0001.ply";
  spit(ply, slurp(ply).substr(0, 300));
  EXPECT_EQ(open(p), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("frame_0001"), std::string::npos) << skirt_last_error();

  p = copy("truncated_npz");
  const fs::path npz = p / "frames" / "test" / "frame_0000.npz";
  spit(npz, slurp(npz).substr(0, 40));
  EXPECT_EQ(open(p), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("frame_0000"), std::string::npos) << skirt_last_error();

  p = copy("missing_frame");
  fs::remove(p / "frames" / "train" / "frame_0000.ply");
  const skirt_status gone = open(p);
  EXPECT_TRUE(gone == SKIRT_ERROR_IO || gone == SKIRT_ERROR_FORMAT) << gone;
  EXPECT_NE(std::string(skirt_last_error()).find("frame_0000"), std::string::npos) << skirt_last_error();
}
