// test_io_bvh.cpp: .bvh parsing and forward kinematics: a hand-made clip with known answers (which pins
// the intrinsic channel order and the root translation), CMU motion from Debian's assimp-testmodels
// (structure counted independently, bone lengths constant over every frame, rotations orthonormal), and
// malformed files rejected with the line named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <sstream>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/bvh.hpp"
#include "test_support.hpp"

namespace skirt::io {
namespace {

using test::expect_error;

const char* kClip =
    "HIERARCHY\n"
    "ROOT root\n"
    "{\n"
    "  OFFSET 1 2 3\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT child\n"
    "  {\n"
    "    OFFSET 0 0 1\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 1 0 0\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.5\n"
    "0 0 0 0 0 0 0 0 0\n"
    "10 20 30 90 90 0 0 0 90\n";

void expect_vec(const std::vector<float>& p, int j, float x, float y, float z) {
  EXPECT_NEAR(p[3 * j], x, 1e-5f) << "joint " << j;
  EXPECT_NEAR(p[3 * j + 1], y, 1e-5f) << "joint " << j;
  EXPECT_NEAR(p[3 * j + 2], z, 1e-5f) << "joint " << j;
}

TEST(Bvh, HandMadeClipKnownAnswers) {
  const BvhClip c = parse_bvh(kClip, "clip.bvh");
  ASSERT_EQ(c.joints.size(), 3u);
  EXPECT_EQ(c.num_channels, 9);
  EXPECT_EQ(c.num_frames, 2);
  EXPECT_FLOAT_EQ(c.frame_time, 0.5f);
  EXPECT_EQ(c.joints[1].name, "child");
  EXPECT_EQ(c.joints[1].parent, 0);
  EXPECT_EQ(c.joints[1].channel_offset, 6);
  EXPECT_EQ(c.joints[1].channels, (std::vector<int>{kZrotation, kXrotation, kYrotation}));
  EXPECT_TRUE(c.joints[2].end_site);
  EXPECT_EQ(c.joints[2].name, "child_End");
  EXPECT_EQ(c.find_joint("child"), 1);
  EXPECT_EQ(c.find_joint("nobody"), -1);

  // Rest frame: offsets only (the root's translation is OFFSET + position channels).
  expect_vec(global_positions(c, 0), 0, 1, 2, 3);
  expect_vec(global_positions(c, 0), 1, 1, 2, 4);
  expect_vec(global_positions(c, 0), 2, 2, 2, 4);

  // Frame 1: the root turns Zrotation 90 then Xrotation 90, intrinsic, so R = Rz(90) Rx(90).
  const std::array<float, 9> r = rotation_matrix(c, 1, 0);
  const float want[9] = {0, 0, 1, 1, 0, 0, 0, 1, 0};
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(r[i], want[i], 1e-6f) << i;
  // child = root + R (0, 0, 1) = (11, 22, 33) + (1, 0, 0); the extrinsic order would give (11, 21, 33).
  // end = child + R Ry(90) (1, 0, 0) = child + R (0, 0, -1) = child + (-1, 0, 0).
  const std::vector<float> p = global_positions(c, 1);
  expect_vec(p, 0, 11, 22, 33);
  expect_vec(p, 1, 12, 22, 33);
  expect_vec(p, 2, 11, 22, 33);
  const BvhPose pose = forward_kinematics(c, 1);
  EXPECT_EQ(pose.positions, p);
  EXPECT_EQ(pose.rotations.size(), 27u);

  expect_error([&] { rotation_matrix(c, 2, 0); }, ErrorCode::kInvalidArgument, {"frame 2"});
  expect_error([&] { rotation_matrix(c, 0, 3); }, ErrorCode::kInvalidArgument, {"joint 3"});
  expect_error([&] { global_positions(c, -1); }, ErrorCode::kInvalidArgument, {"frame -1"});
}

// Independent structure scan: joints (ROOT + JOINT + End Site) and the sum of CHANNELS counts.
void scan(const std::string& path, int& joints, int& channels, int& frames) {
  const std::vector<unsigned char> b = read_file(path);
  std::istringstream in(std::string(b.begin(), b.end()));
  std::string w;
  joints = channels = frames = 0;
  while (in >> w) {
    if (w == "ROOT" || w == "JOINT" || w == "End") ++joints;
    if (w == "CHANNELS") {
      int n;
      in >> n;
      channels += n;
    }
    if (w == "Frames:") in >> frames;
  }
}

void check_rigid(const BvhClip& c, int step) {
  for (int f = 0; f < c.num_frames; f += step) {
    const BvhPose pose = forward_kinematics(c, f);
    for (size_t j = 0; j < c.joints.size(); ++j) {
      const BvhJoint& jt = c.joints[j];
      // World rotations stay orthonormal with determinant 1.
      const float* m = &pose.rotations[9 * j];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          const float dot = m[a] * m[b] + m[3 + a] * m[3 + b] + m[6 + a] * m[6 + b];
          ASSERT_NEAR(dot, a == b ? 1.f : 0.f, 1e-5f) << "frame " << f << " joint " << j;
        }
      }
      const float det =
          m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) + m[2] * (m[3] * m[7] - m[4] * m[6]);
      ASSERT_NEAR(det, 1.f, 1e-5f);
      const bool translates =
          std::any_of(jt.channels.begin(), jt.channels.end(), [](int ch) { return ch <= kZposition; });
      if (jt.parent < 0 || translates) continue;
      // Bone length = |OFFSET| in every frame.
      const float* a = &pose.positions[3 * j];
      const float* p = &pose.positions[3 * jt.parent];
      const float len =
          std::sqrt((a[0] - p[0]) * (a[0] - p[0]) + (a[1] - p[1]) * (a[1] - p[1]) + (a[2] - p[2]) * (a[2] - p[2]));
      const float want =
          std::sqrt(jt.offset[0] * jt.offset[0] + jt.offset[1] * jt.offset[1] + jt.offset[2] * jt.offset[2]);
      ASSERT_NEAR(len, want, 1e-4f * (1.f + want)) << "frame " << f << " joint " << jt.name;
    }
  }
}

TEST(Bvh, CmuMotionFromAssimpTestModels) {
  const std::string path = "/usr/share/assimp/models/BVH/01_01.bvh";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " absent (Debian package assimp-testmodels)";
  const BvhClip c = read_bvh(path);
  int joints, channels, frames;
  scan(path, joints, channels, frames);
  EXPECT_EQ(static_cast<int>(c.joints.size()), joints);
  EXPECT_EQ(c.num_channels, channels);
  EXPECT_EQ(c.num_frames, frames);
  EXPECT_EQ(c.motion.size(), static_cast<size_t>(frames) * channels);
  EXPECT_NEAR(c.frame_time, 1.f / 120.f, 1e-6f);  // "Frame Time: .0083333"
  EXPECT_EQ(c.joints[0].name, "Hips");
  EXPECT_EQ(c.joints[c.find_joint("LeftUpLeg")].parent, c.find_joint("LHipJoint"));
  // The first row starts "9.3722 17.8693 -17.3198" and the root OFFSET is zero.
  expect_vec(global_positions(c, 0), 0, 9.3722f, 17.8693f, -17.3198f);
  check_rigid(c, 1);
  // The subject walks: the root ends far from where it started.
  const std::vector<float> a = global_positions(c, 0), b = global_positions(c, c.num_frames - 1);
  EXPECT_GT(std::hypot(a[0] - b[0], a[2] - b[2]), 10.f);

  const std::string boxing = "/usr/share/assimp/models/BVH/Boxing_Toes.bvh";  // Z X Y channel order
  if (std::filesystem::exists(boxing)) {
    const BvhClip x = read_bvh(boxing);
    scan(boxing, joints, channels, frames);
    EXPECT_EQ(static_cast<int>(x.joints.size()), joints);
    EXPECT_EQ(x.num_frames, frames);
    EXPECT_EQ(x.motion.size(), static_cast<size_t>(frames) * channels);
    check_rigid(x, 7);
  }
}

std::string clip_with(const std::string& from, const std::string& to) {
  std::string s = kClip;
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(Bvh, MalformedRejectedWithLine) {
  auto parse = [](const std::string& s) { return parse_bvh(s, "bad.bvh"); };
  const auto F = ErrorCode::kFormat;
  expect_error([&] { parse(clip_with("MOTION", "MOTON")); }, F, {"bad.bvh", "no MOTION section"});
  expect_error([&] { parse(clip_with("Yrotation\n  JOINT", "Wrotation\n  JOINT")); }, F,
               {"bad.bvh line 5", "unknown channel 'Wrotation'"});
  expect_error([&] { parse(clip_with("CHANNELS 3", "CHANNELS 7")); }, F, {"line 9", "CHANNELS count '7'"});
  expect_error([&] { parse(clip_with("OFFSET 0 0 1", "OFFSET 0 x 1")); }, F,
               {"line 8", "OFFSET value: 'x' is not a number"});
  expect_error([&] { parse(clip_with("    OFFSET 0 0 1\n", "")); }, F, {"line 13", "joint 'child' has no OFFSET"});
  expect_error([&] { parse(clip_with("      OFFSET 1 0 0\n", "      OFFSET 1 0 0\n      CHANNELS 1 Xrotation\n")); }, F,
               {"line 13", "End Site cannot have CHANNELS"});
  expect_error([&] { parse(clip_with("}\nMOTION", "MOTION")); }, F, {"joint 'root' is not closed before MOTION"});
  expect_error([&] { parse(clip_with("  }\n}\n", "  }\n}\n}\n")); }, F, {"line 16", "unmatched '}'"});
  expect_error([&] { parse(clip_with("ROOT root", "ROOT")); }, F, {"line 2", "ROOT without a name"});
  expect_error([&] { parse(clip_with("HIERARCHY", "HIERARCHX")); }, F, {"line 1", "expected 'HIERARCHY'"});
  expect_error([&] { parse(clip_with("Frames: 2", "Frames 2")); }, F, {"line 17", "expected 'Frames: <count>'"});
  expect_error([&] { parse(clip_with("Frame Time: 0.5", "Frame Time: -1")); }, F, {"line 18", "Frame Time"});
  expect_error([&] { parse(clip_with("90 90 0 0 0 90", "90 90 0 0 90")); }, F,
               {"line 20", "frame 1: expected 9 values, found 8"});
  expect_error([&] { parse(clip_with("10 20 30", "10 2O 30")); }, F,
               {"line 20", "frame 1, value 1: '2O' is not a number"});
  expect_error([&] { parse(clip_with("Frames: 2", "Frames: 3")); }, F, {"declares 3 frames, found 2"});
  // Rows past the declared count are ignored, as in Boxing_Toes.bvh (3069 declared, 3070 rows).
  const BvhClip one = parse(clip_with("Frames: 2", "Frames: 1"));
  EXPECT_EQ(one.num_frames, 1);
  EXPECT_EQ(one.motion.size(), 9u);
  expect_error([] { read_bvh("/nonexistent/skirt/a.bvh"); }, ErrorCode::kIo, {"/nonexistent/skirt/a.bvh"});
  // Blank lines and a glued brace are fine.
  EXPECT_NO_THROW(parse(clip_with("ROOT root\n{", "ROOT root{\n\n")));
}

// Every prefix and many single-character corruptions either parse or throw skirt::Error.
TEST(Bvh, DamagedTextNeverCrashes) {
  const std::string text = kClip;
  for (size_t i = 0; i < text.size(); ++i) {
    for (char v : {'\0', '{', '}', ' ', '\n', '7', 'x'}) {
      std::string t = text;
      t[i] = v;
      try {
        const BvhClip c = parse_bvh(t, "d.bvh");
        if (c.num_frames > 0) global_positions(c, c.num_frames - 1);
      } catch (const Error&) {
      }
    }
    try {
      parse_bvh(text.substr(0, i), "d.bvh");
    } catch (const Error&) {
    }
  }
}

}  // namespace
}  // namespace skirt::io
