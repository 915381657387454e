// test_body_retarget.cpp: CMU BVH -> procedural body retargeting (lib/body/retarget.hpp) on the clip
// 01_01 from Debian's assimp-testmodels ("playground: forward jumps, turn around", 120 fps): bone
// directions follow the BVH, bone lengths are preserved, the motion is plausible; pose-sequence files.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "body/procedural_body.hpp"
#include "body/retarget.hpp"
#include "io/bvh.hpp"
#include "io/npy.hpp"
#include "test_support.hpp"

namespace skirt::body {
namespace {

const char* kClip = "/usr/share/assimp/models/BVH/01_01.bvh";

Eigen::Vector3d at(const std::vector<float>& p, size_t j) {
  return Eigen::Vector3d(p[j * 3], p[j * 3 + 1], p[j * 3 + 2]);
}

struct Fixture {
  io::BvhClip clip;
  BodyModel body;
  PoseSequence seq;
  JointTransforms jt;
  std::vector<int> map;
  int stride = 4;
};

const Fixture& fixture() {
  static Fixture* f = [] {
    auto* x = new Fixture;
    x->clip = io::read_bvh(kClip);
    x->body = make_procedural_body();
    RetargetOptions opt;
    opt.stride = x->stride;
    x->seq = retarget_bvh(x->clip, x->body, opt);
    x->jt = forward_kinematics(x->body, x->seq.batch(0, x->seq.frames));
    x->map = map_bvh_joints(x->clip, x->body);
    return x;
  }();
  return *f;
}

class BodyRetarget : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(kClip)) GTEST_SKIP() << kClip << " missing (apt install assimp-testmodels)";
  }
};

TEST_F(BodyRetarget, EveryProceduralJointMapsAndTheSequenceIsComplete) {
  const Fixture& f = fixture();
  for (int j = 0; j < f.body.num_joints; ++j) EXPECT_GE(f.map[j], 0) << f.body.joint_names[j];
  EXPECT_EQ(f.clip.joints[f.map[0]].name, "Hips");
  EXPECT_EQ(f.clip.joints[f.map[1]].name, "LeftUpLeg");
  EXPECT_EQ(f.seq.frames, (f.clip.num_frames + f.stride - 1) / f.stride);
  EXPECT_FLOAT_EQ(f.seq.frame_time, f.clip.frame_time * f.stride);
  EXPECT_EQ(f.seq.joints, 24);
}

// Worst relative bone-length change and worst cosine between single-child model bones and their BVH bones.
void check_bones(const io::BvhClip& clip, const BodyModel& m, const PoseSequence& seq, const JointTransforms& jt,
                 int stride, const std::vector<int>& map) {
  const int J = m.num_joints;
  double worst_cos = 1, worst_len = 0;
  int checked = 0;
  for (int fr = 0; fr < seq.frames; ++fr) {
    const std::vector<float> bp = io::global_positions(clip, fr * stride);
    for (int c = 1; c < J; ++c) {
      const int j = m.parents[c];
      const Eigen::Vector3d dm = at(jt.posed_joints, fr * J + c) - at(jt.posed_joints, fr * J + j);
      const double rest = (at(m.rest_joints, c) - at(m.rest_joints, j)).norm();
      worst_len = std::max(worst_len, std::fabs(dm.norm() - rest) / rest);
      if (map[c] < 0 || map[j] < 0) continue;
      const Eigen::Vector3d db = at(bp, map[c]) - at(bp, map[j]);
      // Single-child bones with a non-degenerate BVH counterpart must be parallel.
      int children = 0;
      for (int k = 1; k < J; ++k) children += m.parents[k] == j;
      if (children == 1 && db.norm() > 1e-3) {
        worst_cos = std::min(worst_cos, dm.normalized().dot(db.normalized()));
        ++checked;
      }
    }
  }
  EXPECT_LT(worst_len, 1e-4);
  EXPECT_GT(worst_cos, 0.9999);
  EXPECT_GT(checked, seq.frames * 10);
}

TEST_F(BodyRetarget, BonesPointWhereTheBvhBonesPointAndKeepTheirLengths) {
  const Fixture& f = fixture();
  check_bones(f.clip, f.body, f.seq, f.jt, f.stride, f.map);
}

// The other two clips of the package: CMU 01_03 and the MotionBuilder-named Boxing_Toes.
TEST_F(BodyRetarget, OtherClipsRetargetToo) {
  const Fixture& f = fixture();
  for (const char* name : {"01_03.bvh", "Boxing_Toes.bvh"}) {
    const std::string path = std::string("/usr/share/assimp/models/BVH/") + name;
    if (!std::filesystem::exists(path)) continue;
    SCOPED_TRACE(name);
    const io::BvhClip clip = io::read_bvh(path);
    RetargetOptions opt;
    opt.stride = 10;
    const PoseSequence seq = retarget_bvh(clip, f.body, opt);
    const std::vector<int> map = map_bvh_joints(clip, f.body);
    int mapped = 0;
    for (int b : map) mapped += b >= 0;
    EXPECT_GE(mapped, 21);
    check_bones(clip, f.body, seq, forward_kinematics(f.body, seq.batch(0, seq.frames)), opt.stride, map);
  }
}

TEST_F(BodyRetarget, MotionIsPlausibleForwardJumps) {
  const Fixture& f = fixture();
  const int J = f.body.num_joints, F = f.seq.frames;
  double min_up = 1e9, max_travel = 0, min_foot = 1e9, max_foot = -1e9;
  std::vector<double> lf(F), rf(F);
  for (int fr = 0; fr < F; ++fr) {
    const Eigen::Vector3d pelvis = at(f.jt.posed_joints, fr * J + 0), head = at(f.jt.posed_joints, fr * J + 15);
    min_up = std::min(min_up, head.y() - pelvis.y());
    max_travel = std::max(max_travel, std::hypot(pelvis.x(), pelvis.z()));
    lf[fr] = at(f.jt.posed_joints, fr * J + 7).y();
    rf[fr] = at(f.jt.posed_joints, fr * J + 8).y();
    min_foot = std::min({min_foot, lf[fr], rf[fr]});
    max_foot = std::max({max_foot, lf[fr], rf[fr]});
  }
  // Correlation of the two ankles' heights: two-footed jumps lift both feet together.
  double ml = 0, mr = 0, slr = 0, sll = 0, srr = 0;
  for (int fr = 0; fr < F; ++fr) ml += lf[fr] / F, mr += rf[fr] / F;
  for (int fr = 0; fr < F; ++fr) {
    slr += (lf[fr] - ml) * (rf[fr] - mr);
    sll += (lf[fr] - ml) * (lf[fr] - ml);
    srr += (rf[fr] - mr) * (rf[fr] - mr);
  }
  const double corr = slr / std::sqrt(sll * srr);
  std::cout << "01_01: frames " << F << ", min head-above-pelvis " << min_up << " m, max root travel " << max_travel
            << " m, ankle height range [" << min_foot << ", " << max_foot << "] m, L/R ankle-height correlation "
            << corr << "\n";
  // Jumps go forward: when the root first gets 1 m from its start, it has moved along the direction the
  // body faced at the start (model forward +z turned by the global orientation).
  int away = 0;
  while (away < F - 1 && std::hypot(at(f.jt.posed_joints, away * J).x(), at(f.jt.posed_joints, away * J).z()) < 1.0)
    ++away;
  const Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>> R0(&f.jt.rotations[0]);
  Eigen::Vector3d facing = (R0 * Eigen::Vector3f(0, 0, 1)).cast<double>(), moved = at(f.jt.posed_joints, away * J);
  facing.y() = moved.y() = 0;
  const double forward_cos = facing.normalized().dot(moved.normalized());
  std::cout << "01_01: 1 m away at " << away * f.seq.frame_time << " s, cos(facing, travel) = " << forward_cos << "\n";
  EXPECT_GT(forward_cos, 0.8);
  EXPECT_GT(min_up, 0.3);                // upright throughout
  EXPECT_GT(max_travel, 1.0);            // jumps forward over metres
  EXPECT_LT(max_travel, 20.0);           // not scaled absurdly (a playground)
  EXPECT_GT(max_foot - min_foot, 0.15);  // feet leave the ground
  EXPECT_GT(corr, 0.6);
  // Grounded: at the lowest moment the ankles sit at their rest height above the soles (y = 0).
  float sole = 1e9f;
  for (size_t i = 1; i < f.body.vertices.size(); i += 3) sole = std::min(sole, f.body.vertices[i]);
  EXPECT_NEAR(min_foot, f.body.rest_joints[7 * 3 + 1] - sole, 0.05);
}

TEST_F(BodyRetarget, ClipDrivesTheBodyOnTheDevice) {
  const Fixture& f = fixture();
  BodyPoser poser(test::runtime(), f.body);
  const PoseBatch b = f.seq.batch(f.seq.frames / 2, 4);
  const PosedMeshes dev = poser.pose_to_host(b), cpu = pose_cpu(f.body, b);
  float d = 0;
  for (size_t i = 0; i < cpu.vertices.size(); ++i) d = std::max(d, std::fabs(dev.vertices[i] - cpu.vertices[i]));
  EXPECT_LT(d, 1e-5);
  // The posed body stays a body: its vertical extent is within 0.5-1.2 of the rest height in every frame.
  float rest_lo = 1e9f, rest_hi = -1e9f;
  for (size_t i = 1; i < f.body.vertices.size(); i += 3)
    rest_lo = std::min(rest_lo, f.body.vertices[i]), rest_hi = std::max(rest_hi, f.body.vertices[i]);
  for (int fr = 0; fr < 4; ++fr) {
    float lo = 1e9f, hi = -1e9f;
    for (int v = 0; v < f.body.num_vertices; ++v) {
      const float y = dev.vertices[(fr * f.body.num_vertices + v) * 3 + 1];
      lo = std::min(lo, y), hi = std::max(hi, y);
    }
    EXPECT_GT(hi - lo, 0.5f * (rest_hi - rest_lo));
    EXPECT_LT(hi - lo, 1.2f * (rest_hi - rest_lo));
  }
}

TEST_F(BodyRetarget, UnmappableModelsAndBrokenMotionAreRejected) {
  const Fixture& f = fixture();
  BodyModel renamed = f.body;
  for (std::string& n : renamed.joint_names) n = "bone_" + n;
  try {
    retarget_bvh(f.clip, renamed);
    ADD_FAILURE() << "a model without SMPL joint names was retargeted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("unmapped: bone_pelvis"), std::string::npos) << e.what();
  }
  io::BvhClip clip = f.clip;
  clip.motion[static_cast<size_t>(5) * clip.num_channels + 7] = std::nanf("");
  RetargetOptions opt;
  opt.num_frames = 10;
  try {
    retarget_bvh(clip, f.body, opt);
    ADD_FAILURE() << "NaN motion accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidValue);
    EXPECT_NE(std::string(e.what()).find("frame 5, channel 7"), std::string::npos) << e.what();
  }
}

TEST(BodyPoseSequence, WritesAndReadsBack) {
  PoseSequence q;
  q.frames = 3;
  q.joints = 4;
  q.frame_time = 1.f / 30;
  q.poses = test::random_floats(36, 1);
  q.trans = test::random_floats(9, 2);
  q.parents = {-1, 0, 1, 2};
  const std::string path = test::temp_dir() + "/seq.npz";
  write_pose_sequence(path, q);
  const PoseSequence r = read_pose_sequence(path);
  EXPECT_EQ(r.frames, 3);
  EXPECT_EQ(r.joints, 4);
  EXPECT_EQ(r.frame_time, q.frame_time);
  EXPECT_EQ(r.poses, q.poses);
  EXPECT_EQ(r.trans, q.trans);
  EXPECT_EQ(r.parents, q.parents);
  const PoseBatch b = r.batch(1, 2);
  EXPECT_EQ(b.frames, 2);
  EXPECT_EQ(b.poses[0], q.poses[12]);
  EXPECT_THROW(r.batch(2, 2), Error);
}

TEST(BodyPoseSequence, MalformedFilesAreRejected) {
  const std::string dir = test::temp_dir();
  auto expect = [&](const std::map<std::string, io::NpyArray>& a, const std::string& text) {
    const std::string path = dir + "/bad.npz";
    io::write_npz(path, a, false);
    try {
      read_pose_sequence(path);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(path + ": " + text), std::string::npos) << e.what();
    }
  };
  const io::NpyArray poses = io::make_npy(std::vector<float>(2 * 12, 0.f), {2, 12});
  const io::NpyArray trans = io::make_npy(std::vector<float>(6, 0.f), {2, 3});
  const io::NpyArray ft = io::make_npy(std::vector<float>{0.01f}, {});
  expect({{"trans", trans}, {"frame_time", ft}}, "missing entry 'poses'");
  expect({{"poses", poses}, {"frame_time", ft}}, "missing entry 'trans'");
  expect({{"poses", io::make_npy(std::vector<float>(14, 0.f), {2, 7})}, {"trans", trans}, {"frame_time", ft}},
         "entry 'poses': shape (2, 7), expected (F, J*3)");
  expect({{"poses", poses}, {"trans", io::make_npy(std::vector<float>(3, 0.f), {1, 3})}, {"frame_time", ft}},
         "entry 'trans': expected (F=2, 3)");
  expect({{"poses", poses}, {"trans", trans}}, "missing entry 'frame_time'");
  std::vector<float> nan(24, 0.f);
  nan[13] = std::nanf("");
  expect({{"poses", io::make_npy(nan, {2, 12})}, {"trans", trans}, {"frame_time", ft}},
         "entry 'poses': frame 1: NaN/Inf");
}

}  // namespace
}  // namespace skirt::body
