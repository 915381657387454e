// test_capi_body.cpp: body models through the C API: procedural options, .npz loading errors, counts,
// posing and posmaps (NULL handles, small buffers, NaN/Inf poses) and BVH motion loading.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skirt.h"

namespace fs = std::filesystem;

namespace {

class CapiBody : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
    ASSERT_EQ(skirt_body_create_procedural(nullptr, &body_), SKIRT_OK) << skirt_last_error();
    ASSERT_EQ(skirt_body_info(body_, &V_, &J_, nullptr), SKIRT_OK);
    dir_ = fs::temp_directory_path() / ("skirt_capi_body_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() {
    skirt_body_destroy(body_);
    skirt_context_destroy(ctx_);
    fs::remove_all(dir_);
  }
  static skirt_context* ctx_;
  static skirt_body* body_;
  static int32_t V_, J_;
  static fs::path dir_;
};
skirt_context* CapiBody::ctx_ = nullptr;
skirt_body* CapiBody::body_ = nullptr;
int32_t CapiBody::V_ = 0, CapiBody::J_ = 0;
fs::path CapiBody::dir_;

}  // namespace

TEST_F(CapiBody, ProceduralOptionsAndCounts) {
  skirt_procedural_options_init(nullptr);
  skirt_procedural_options o;
  skirt_procedural_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_FLOAT_EQ(o.height, 1.70f);
  EXPECT_EQ(o.target_vertices, 7000);
  o.target_vertices = 2500;
  o.height = 1.5f;
  skirt_body* small = nullptr;
  ASSERT_EQ(skirt_body_create_procedural(&o, &small), SKIRT_OK) << skirt_last_error();
  int32_t v = 0, j = 0, f = 0;
  EXPECT_EQ(skirt_body_info(small, &v, &j, &f), SKIRT_OK);
  EXPECT_EQ(j, 24);
  EXPECT_LT(v, V_);
  EXPECT_GT(f, v);  // a closed triangle mesh has about 2V faces
  EXPECT_EQ(skirt_body_info(small, nullptr, nullptr, nullptr), SKIRT_OK);
  skirt_body_destroy(small);
  EXPECT_EQ(skirt_body_info(nullptr, &v, &j, &f), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_create_procedural(&o, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  o.struct_size = 4;
  skirt_body* b = reinterpret_cast<skirt_body*>(1);
  EXPECT_EQ(skirt_body_create_procedural(&o, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(b, nullptr);  // *out is cleared on failure
  skirt_body_destroy(nullptr);
}

TEST_F(CapiBody, LoadNpzErrors) {
  skirt_body* b = nullptr;
  EXPECT_EQ(skirt_body_load_npz(nullptr, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_load_npz("x.npz", nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  const std::string missing = (dir_ / "missing.npz").string();
  EXPECT_EQ(skirt_body_load_npz(missing.c_str(), &b), SKIRT_ERROR_IO);
  EXPECT_NE(std::string(skirt_last_error()).find("missing.npz"), std::string::npos);
  const std::string bad = (dir_ / "bad.npz").string();
  std::ofstream(bad) << "this is not a zip archive";
  EXPECT_EQ(skirt_body_load_npz(bad.c_str(), &b), SKIRT_ERROR_FORMAT);
  EXPECT_EQ(b, nullptr);
  // A valid npz that is not a body model.
  const char* data = std::getenv("SKIRT_TEST_DATA");
  if (data) {
    const std::string other = std::string(data) + "/io/pyzipfile_savez.npz";
    EXPECT_EQ(skirt_body_load_npz(other.c_str(), &b), SKIRT_ERROR_FORMAT) << skirt_last_error();
  }
}

TEST_F(CapiBody, PoseShapesTranslationAndErrors) {
  const size_t n = size_t(V_) * 3;
  std::vector<float> poses(2 * J_ * 3, 0.f), trans = {0, 0, 0, 0.25f, 0, 0}, v(2 * n);
  ASSERT_EQ(skirt_body_pose(ctx_, body_, poses.data(), trans.data(), 2, v.data(), v.size()), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  for (size_t i = 0; i < n; i += 3) ASSERT_NEAR(v[n + i] - v[i], 0.25f, 1e-5);
  std::vector<float> rest(n);
  ASSERT_EQ(skirt_body_pose(ctx_, body_, poses.data(), nullptr, 1, rest.data(), rest.size()), SKIRT_OK);
  for (size_t i = 0; i < n; ++i) ASSERT_NEAR(rest[i], v[i], 1e-6);

  EXPECT_EQ(skirt_body_pose(nullptr, body_, poses.data(), nullptr, 1, v.data(), v.size()),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_pose(ctx_, nullptr, poses.data(), nullptr, 1, v.data(), v.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_pose(ctx_, body_, nullptr, nullptr, 1, v.data(), v.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_pose(ctx_, body_, poses.data(), nullptr, 1, nullptr, v.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_pose(ctx_, body_, poses.data(), nullptr, 0, v.data(), v.size()), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_body_pose(ctx_, body_, poses.data(), nullptr, 2, v.data(), v.size() - 1), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("buffer"), std::string::npos);

  poses[J_ * 3 + 7] = std::nanf("");
  EXPECT_EQ(skirt_body_pose(ctx_, body_, poses.data(), nullptr, 2, v.data(), v.size()), SKIRT_ERROR_INVALID_VALUE);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("frame 1"), std::string::npos)
      << skirt_context_last_error(ctx_);
  poses[J_ * 3 + 7] = 0;
  trans[4] = INFINITY;
  EXPECT_EQ(skirt_body_pose(ctx_, body_, poses.data(), trans.data(), 2, v.data(), v.size()), SKIRT_ERROR_INVALID_VALUE);
}

TEST_F(CapiBody, Posmap) {
  const int R = 32;
  std::vector<float> pose(J_ * 3, 0.f), trans = {0, 1, 0}, pm(R * R * 3), pm2(R * R * 3);
  ASSERT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), nullptr, R, pm.data(), pm.size()), SKIRT_OK)
      << skirt_context_last_error(ctx_);
  ASSERT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), trans.data(), R, pm2.data(), pm2.size()), SKIRT_OK);
  int filled = 0;
  for (int i = 0; i < R * R; ++i) {
    const bool f = pm[3 * i] != 0 || pm[3 * i + 1] != 0 || pm[3 * i + 2] != 0;
    filled += f;
    if (f) ASSERT_NEAR(pm2[3 * i + 1] - pm[3 * i + 1], 1.f, 1e-5);  // the translation moves every texel
  }
  EXPECT_GT(filled, R * R / 10);
  EXPECT_LT(filled, R * R);
  EXPECT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), nullptr, 4, pm.data(), pm.size()),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), nullptr, R, pm.data(), pm.size() - 1),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_body_posmap(nullptr, body_, pose.data(), nullptr, R, pm.data(), pm.size()),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_posmap(ctx_, nullptr, pose.data(), nullptr, R, pm.data(), pm.size()),
            SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_posmap(ctx_, body_, nullptr, nullptr, R, pm.data(), pm.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), nullptr, R, nullptr, pm.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  pose[3] = -std::nanf("");
  EXPECT_EQ(skirt_body_posmap(ctx_, body_, pose.data(), nullptr, R, pm.data(), pm.size()), SKIRT_ERROR_INVALID_VALUE);
}

namespace {
// A small CMU-named BVH (centimetres, Y up): enough mapped joints for the retargeter, 4 frames with
// the left knee bending.
std::string tiny_bvh() {
  std::string s =
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 95 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
      "Xrotation Yrotation\n";
  auto chain = [](const std::vector<std::pair<std::string, std::string>>& js) {
    std::string out, close;
    for (const auto& [name, off] : js) {
      out += " JOINT " + name + "\n {\n  OFFSET " + off + "\n  CHANNELS 3 Zrotation Xrotation Yrotation\n";
      close += " }\n";
    }
    return out + "  End Site\n  {\n   OFFSET 0 -3 0\n  }\n" + close;
  };
  s += chain({{"LeftUpLeg", "9 -5 0"}, {"LeftLeg", "0 -42 0"}, {"LeftFoot", "0 -40 0"}});
  s += chain({{"RightUpLeg", "-9 -5 0"}, {"RightLeg", "0 -42 0"}, {"RightFoot", "0 -40 0"}});
  s += chain({{"Spine", "0 10 0"}, {"Spine1", "0 15 0"}, {"Neck", "0 20 0"}, {"Head", "0 10 0"}});
  s += chain({{"LeftArm", "18 45 0"}, {"LeftForeArm", "28 0 0"}, {"LeftHand", "25 0 0"}});
  s += chain({{"RightArm", "-18 45 0"}, {"RightForeArm", "-28 0 0"}, {"RightHand", "-25 0 0"}});
  s += "}\nMOTION\nFrames: 4\nFrame Time: 0.0333333\n";
  const int channels = 6 + 16 * 3;
  for (int f = 0; f < 4; ++f) {
    for (int c = 0; c < channels; ++c) {
      float v = c == 1 ? 95.f : 0.f;
      if (c == 6 + 1 * 3 + 1) v = 10.f * f;  // LeftLeg Xrotation
      s += std::to_string(v) + (c + 1 < channels ? " " : "\n");
    }
  }
  return s;
}
}  // namespace

TEST_F(CapiBody, MotionFromBvh) {
  const std::string path = (dir_ / "walk.bvh").string();
  std::ofstream(path) << tiny_bvh();
  int32_t frames = 0;
  ASSERT_EQ(skirt_motion_load(body_, path.c_str(), 1, 0, nullptr, nullptr, 0, &frames), SKIRT_OK) << skirt_last_error();
  EXPECT_EQ(frames, 4);
  std::vector<float> poses(size_t(frames) * J_ * 3), trans(size_t(frames) * 3);
  ASSERT_EQ(skirt_motion_load(body_, path.c_str(), 1, 0, poses.data(), trans.data(), poses.size(), &frames), SKIRT_OK)
      << skirt_last_error();
  for (float p : poses) ASSERT_TRUE(std::isfinite(p));
  float change = 0;  // the knee bends over the clip
  for (int i = 0; i < J_ * 3; ++i) change += std::fabs(poses[3 * J_ * 3 + i] - poses[i]);
  EXPECT_GT(change, 0.2f);
  ASSERT_EQ(skirt_motion_load(body_, path.c_str(), 2, 0, nullptr, nullptr, 0, &frames), SKIRT_OK);
  EXPECT_EQ(frames, 2);
  ASSERT_EQ(skirt_motion_load(body_, path.c_str(), 1, 3, nullptr, nullptr, 0, &frames), SKIRT_OK);
  EXPECT_EQ(frames, 3);

  EXPECT_EQ(skirt_motion_load(body_, path.c_str(), 1, 0, poses.data(), trans.data(), 5, &frames),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_motion_load(body_, path.c_str(), 1, 0, poses.data(), nullptr, poses.size(), &frames),
            SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_motion_load(nullptr, path.c_str(), 1, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_motion_load(body_, nullptr, 1, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_motion_load(body_, path.c_str(), 1, 0, nullptr, nullptr, 0, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_motion_load(body_, path.c_str(), 0, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_INVALID_ARGUMENT);
  const std::string missing = (dir_ / "missing.bvh").string();
  EXPECT_EQ(skirt_motion_load(body_, missing.c_str(), 1, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_IO);
  const std::string bad = (dir_ / "bad.bvh").string();
  std::ofstream(bad) << "HIERARCHY\nROOT Hips\n{\n OFFSET 0 x 0\n";
  EXPECT_EQ(skirt_motion_load(body_, bad.c_str(), 1, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_FORMAT)
      << skirt_last_error();
  const std::string bad_npz = (dir_ / "bad.npz").string();
  std::ofstream(bad_npz) << "PK not really";
  EXPECT_EQ(skirt_motion_load(body_, bad_npz.c_str(), 1, 0, nullptr, nullptr, 0, &frames), SKIRT_ERROR_FORMAT);
}
