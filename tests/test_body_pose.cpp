// test_body_pose.cpp: forward kinematics, blend shapes and skinning (lib/body/posing.hpp) on the
// synthetic chain body: identities of the CPU reference, an independent Eigen FK, and device == CPU.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "body/procedural_body.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"
#include "test_body_chain.hpp"
#include "test_support.hpp"

namespace skirt::body {
namespace {

PoseBatch random_batch(const BodyModel& m, int frames, uint32_t seed, float scale = 0.8f) {
  PoseBatch b;
  b.frames = frames;
  b.poses = test::random_floats(static_cast<size_t>(frames) * m.num_joints * 3, seed, -scale, scale);
  b.trans = test::random_floats(static_cast<size_t>(frames) * 3, seed + 1, -0.5f, 0.5f);
  b.betas = test::random_floats(m.num_shape, seed + 2, -1.f, 1.f);
  return b;
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float d = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) d = std::max(d, std::fabs(a[i] - b[i]));
  return d;
}

TEST(BodyPose, RodriguesMatchesEigenAndRoundTrips) {
  for (float scale : {1e-7f, 1e-3f, 0.5f, 3.0f}) {
    const std::vector<float> aa = test::random_floats(30, 7, -scale, scale);
    for (int i = 0; i < 10; ++i) {
      const std::array<float, 9> R = rodrigues(&aa[i * 3]);
      const Eigen::Vector3d v(aa[i * 3], aa[i * 3 + 1], aa[i * 3 + 2]);
      const Eigen::Matrix3d E =
          v.norm() > 0 ? Eigen::AngleAxisd(v.norm(), v.normalized()).toRotationMatrix() : Eigen::Matrix3d::Identity();
      for (int k = 0; k < 9; ++k) EXPECT_NEAR(R[k], E(k / 3, k % 3), 1e-6) << "scale " << scale;
      if (v.norm() > 1e-3 && v.norm() < 3.0) {
        const std::array<float, 3> back = rotation_to_axis_angle(R);
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], aa[i * 3 + k], 2e-5);
      }
    }
  }
}

TEST(BodyPose, ZeroPoseGivesTemplate) {
  const BodyModel m = test::make_chain_body();
  PoseBatch b;
  b.frames = 2;
  b.poses.assign(2 * m.num_joints * 3, 0.f);
  b.trans = {0, 0, 0, 0.1f, -0.2f, 0.3f};
  const PosedMeshes p = pose_cpu(m, b);
  for (int i = 0; i < m.num_vertices * 3; ++i) {
    EXPECT_NEAR(p.vertices[i], m.vertices[i], 1e-6);
    EXPECT_NEAR(p.vertices[m.num_vertices * 3 + i], m.vertices[i] + b.trans[3 + i % 3], 1e-6);
  }
  const JointTransforms jt = forward_kinematics(m, b);
  for (int j = 0; j < m.num_joints; ++j)
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(jt.A[j * 16 + r * 4 + c], r == c ? 1.f : 0.f, 1e-7);
  for (float f : jt.pose_feature) EXPECT_EQ(f, 0.f);
}

TEST(BodyPose, WeightsSumToOneAndRegressorReproducesJoints) {
  const BodyModel m = test::make_chain_body();
  for (int v = 0; v < m.num_vertices; ++v) {
    float s = 0;
    for (int j = 0; j < m.num_joints; ++j) s += m.weights[v * m.num_joints + j];
    EXPECT_NEAR(s, 1.f, 1e-6);
  }
  const std::vector<float> J = shaped_joints(m, {0.f, 0.f});
  EXPECT_LT(max_abs_diff(J, m.rest_joints), 1e-6);
  // A height-stretch beta moves the regressed joints up proportionally.
  const std::vector<float> Js = shaped_joints(m, {1.f});
  for (int j = 0; j < m.num_joints; ++j) EXPECT_NEAR(Js[j * 3 + 1], m.rest_joints[j * 3 + 1] * 1.1f, 1e-6);
}

TEST(BodyPose, RotatingOneJointMovesOnlyItsSubtree) {
  const BodyModel m = test::make_chain_body(/*pose_blend_shapes=*/false);
  const int J = m.num_joints;
  PoseBatch b;
  b.frames = 1;
  b.poses.assign(J * 3, 0.f);
  b.poses[2 * 3 + 2] = 0.9f;  // bend joint 2 about z
  const PosedMeshes p = pose_cpu(m, b);
  const JointTransforms jt = forward_kinematics(m, b);
  int moved = 0, fixed = 0;
  for (int v = 0; v < m.num_vertices; ++v) {
    const float w_sub = m.weights[v * J + 2] + m.weights[v * J + 3];
    float d = 0;
    for (int k = 0; k < 3; ++k) d = std::max(d, std::fabs(p.vertices[v * 3 + k] - m.vertices[v * 3 + k]));
    if (w_sub == 0.f) {
      EXPECT_LT(d, 1e-6) << "vertex " << v << " outside the subtree moved";
      ++fixed;
    } else if (w_sub == 1.f && m.vertices[v * 3 + 1] > 0.65f) {
      EXPECT_GT(d, 1e-3) << "vertex " << v << " in the subtree did not move";
      ++moved;
    }
  }
  EXPECT_GT(moved, 50);
  EXPECT_GT(fixed, 50);
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(jt.posed_joints[j * 3 + k], m.rest_joints[j * 3 + k], 1e-6);
  EXPECT_GT(std::fabs(jt.posed_joints[3 * 3 + 0]), 0.2f);  // joint 3 swung sideways
}

TEST(BodyPose, ForwardKinematicsMatchesIndependentEigenChain) {
  const BodyModel m = test::make_chain_body();
  const PoseBatch b = random_batch(m, 3, 11);
  const JointTransforms jt = forward_kinematics(m, b);
  const std::vector<float> rest = shaped_joints(m, b.betas);
  for (int f = 0; f < b.frames; ++f) {
    Eigen::Affine3d G = Eigen::Affine3d::Identity();
    for (int j = 0; j < m.num_joints; ++j) {
      const float* a = &b.poses[(f * m.num_joints + j) * 3];
      const Eigen::Vector3d v(a[0], a[1], a[2]);
      const Eigen::Vector3d Jj(rest[j * 3], rest[j * 3 + 1], rest[j * 3 + 2]);
      const Eigen::Vector3d off =
          j == 0 ? Jj : Jj - Eigen::Vector3d(rest[(j - 1) * 3], rest[(j - 1) * 3 + 1], rest[(j - 1) * 3 + 2]);
      G = G * Eigen::Translation3d(off) * Eigen::AngleAxisd(v.norm(), v.normalized());
      const Eigen::Vector3d t(b.trans[f * 3], b.trans[f * 3 + 1], b.trans[f * 3 + 2]);
      const Eigen::Vector3d pj = G.translation() + t;
      // A_j maps the rest joint to its posed position: A_j · [J_j; 1] = G_j translation + t.
      const float* A = &jt.A[(f * m.num_joints + j) * 16];
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(jt.posed_joints[(f * m.num_joints + j) * 3 + k], pj[k], 1e-5);
        const double aj = A[k * 4] * Jj[0] + A[k * 4 + 1] * Jj[1] + A[k * 4 + 2] * Jj[2] + A[k * 4 + 3];
        EXPECT_NEAR(aj, pj[k], 1e-5);
      }
    }
  }
}

TEST(BodyPose, LbsEqualsWeightedTransformsOfBlendShapedVertices) {
  const BodyModel m = test::make_chain_body();
  const PoseBatch b = random_batch(m, 2, 21);
  const PosedMeshes p = pose_cpu(m, b);
  const JointTransforms jt = forward_kinematics(m, b);
  const std::vector<float> shaped = shaped_vertices(m, b.betas);
  const int J = m.num_joints, P = m.num_pose_basis;
  for (int f = 0; f < b.frames; ++f) {
    for (int v = 0; v < m.num_vertices; v += 7) {
      Eigen::Vector4d x(shaped[v * 3], shaped[v * 3 + 1], shaped[v * 3 + 2], 1.0);
      for (int k = 0; k < 3; ++k)
        for (int q = 0; q < P; ++q) x[k] += m.posedirs[(v * 3 + k) * P + q] * jt.pose_feature[f * P + q];
      Eigen::Vector4d y = Eigen::Vector4d::Zero();
      for (int j = 0; j < J; ++j) {
        Eigen::Matrix4d A;
        for (int i = 0; i < 16; ++i) A(i / 4, i % 4) = jt.A[(f * J + j) * 16 + i];
        y += m.weights[v * J + j] * (A * x);
      }
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(p.vertices[(f * m.num_vertices + v) * 3 + k], y[k], 1e-5);
    }
  }
  for (size_t i = 0; i + 2 < p.normals.size(); i += 3)
    EXPECT_NEAR(std::hypot(p.normals[i], p.normals[i + 1], p.normals[i + 2]), 1.f, 1e-5);
}

// rest_vertices_cpu is what LBS is applied to: skinning it with T' = sum_j w_j A_j gives pose_cpu's
// vertices, it differs from the shaped template by the pose blend shapes, and is the template at zero pose.
TEST(BodyPose, RestVerticesCarryPoseBlendShapesAndSkinToThePosedBody) {
  const BodyModel m = test::make_chain_body();
  const PoseBatch b = random_batch(m, 2, 61);
  const std::vector<float> rest = rest_vertices_cpu(m, b), shaped = shaped_vertices(m, b.betas);
  const PosedMeshes p = pose_cpu(m, b);
  const JointTransforms jt = forward_kinematics(m, b);
  const int V = m.num_vertices, J = m.num_joints;
  float moved = 0.f;
  for (int f = 0; f < b.frames; ++f)
    for (int v = 0; v < V; ++v) {
      Eigen::Vector4d x(rest[(f * V + v) * 3], rest[(f * V + v) * 3 + 1], rest[(f * V + v) * 3 + 2], 1.0);
      Eigen::Vector4d y = Eigen::Vector4d::Zero();
      for (int j = 0; j < J; ++j) {
        Eigen::Matrix4d A;
        for (int i = 0; i < 16; ++i) A(i / 4, i % 4) = jt.A[(f * J + j) * 16 + i];
        y += m.weights[v * J + j] * (A * x);
      }
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(p.vertices[(f * V + v) * 3 + k], y[k], 1e-5);
        moved = std::max(moved, std::fabs(rest[(f * V + v) * 3 + k] - shaped[v * 3 + k]));
      }
    }
  EXPECT_GT(moved, 1e-3f);  // the chain body's pose blend shapes are not negligible
  PoseBatch zero = b;
  std::fill(zero.poses.begin(), zero.poses.end(), 0.f);
  std::vector<float> shaped2 = shaped;  // both frames of the zero pose
  shaped2.insert(shaped2.end(), shaped.begin(), shaped.end());
  EXPECT_LT(max_abs_diff(rest_vertices_cpu(m, zero), shaped2), 1e-7);
}

TEST(BodyPose, NonFinitePoseIsRejectedNamingFrameAndJoint) {
  const BodyModel m = test::make_chain_body();
  PoseBatch b = random_batch(m, 3, 5);
  b.poses[(1 * m.num_joints + 2) * 3 + 1] = std::nanf("");
  try {
    forward_kinematics(m, b);
    FAIL() << "NaN accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidValue);
    EXPECT_NE(std::string(e.what()).find("frame 1, joint 2 (j2)"), std::string::npos) << e.what();
  }
  b = random_batch(m, 3, 5);
  b.trans[2 * 3] = INFINITY;
  try {
    pose_cpu(m, b);
    FAIL() << "Inf accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidValue);
    EXPECT_NE(std::string(e.what()).find("trans: frame 2"), std::string::npos) << e.what();
  }
  b = random_batch(m, 3, 5);
  b.poses.pop_back();
  EXPECT_THROW(forward_kinematics(m, b), Error);
}

// The same identities on the procedural body's 24-joint SMPL tree: weights sum to 1, zero pose gives the
// template, bending the left knee moves exactly the vertices weighted to its subtree (knee, ankle, foot).
TEST(BodyPose, ProceduralBodySubtreeAndZeroPose) {
  const BodyModel m = make_procedural_body();
  const int J = m.num_joints, V = m.num_vertices;
  ASSERT_EQ(J, 24);
  for (int v = 0; v < V; ++v) {
    float s = 0;
    for (int j = 0; j < J; ++j) s += m.weights[v * J + j];
    ASSERT_NEAR(s, 1.f, 1e-5) << v;
  }
  PoseBatch b;
  b.frames = 2;
  b.poses.assign(2 * J * 3, 0.f);
  b.poses[(J + 4) * 3 + 0] = 1.2f;  // frame 1: left_knee (4) about x
  ASSERT_EQ(m.joint_names[4], "left_knee");
  const PosedMeshes p = pose_cpu(m, b);
  std::vector<bool> sub(J, false);
  for (int j = 0; j < J; ++j)
    for (int a = j; a >= 0 && !sub[j]; a = m.parents[a]) sub[j] = a == 4;
  int moved = 0;
  for (int v = 0; v < V; ++v) {
    float w = 0, d0 = 0, d1 = 0;
    for (int j = 0; j < J; ++j) w += sub[j] ? m.weights[v * J + j] : 0.f;
    for (int k = 0; k < 3; ++k) {
      d0 = std::max(d0, std::fabs(p.vertices[v * 3 + k] - m.vertices[v * 3 + k]));
      d1 = std::max(d1, std::fabs(p.vertices[(V + v) * 3 + k] - m.vertices[v * 3 + k]));
    }
    ASSERT_LT(d0, 1e-6) << "zero pose moved vertex " << v;
    if (w == 0.f) ASSERT_LT(d1, 1e-6) << "vertex " << v << " outside the knee's subtree moved";
    if (w > 0.99f) moved += d1 > 1e-2f;
  }
  EXPECT_GT(moved, 100);
}

TEST(BodyPose, DeviceMatchesCpuForABatch) {
  const BodyModel m = test::make_chain_body();
  BodyPoser poser(test::runtime(), m);
  for (int frames : {4, 5, 1}) {  // 5 and 1: partial groups of the kernel's 4 frames per work-item
    const PoseBatch b = random_batch(m, frames, 31 + frames);
    const PosedMeshes ref = pose_cpu(m, b);
    const PosedMeshes dev = poser.pose_to_host(b);
    EXPECT_LT(max_abs_diff(dev.vertices, ref.vertices), 2e-6);
    EXPECT_LT(max_abs_diff(dev.normals, ref.normals), 2e-6);
    // The optional zero-pose output (shape + pose blend shapes) against its CPU reference.
    Buffer v, n, rest;
    poser.pose(b, v, n, &rest);
    std::vector<float> got(static_cast<size_t>(frames) * m.num_vertices * 3);
    rest.read(test::runtime(), got.data(), got.size() * sizeof(float));
    EXPECT_LT(max_abs_diff(got, rest_vertices_cpu(m, b)), 1e-6);
  }
  // A model without pose blend shapes takes the P == 0 path.
  const BodyModel m0 = test::make_chain_body(false);
  BodyPoser poser0(test::runtime(), m0);
  const PoseBatch b = random_batch(m0, 3, 51);
  EXPECT_LT(max_abs_diff(poser0.pose_to_host(b).vertices, pose_cpu(m0, b).vertices), 2e-6);
}

}  // namespace
}  // namespace skirt::body
