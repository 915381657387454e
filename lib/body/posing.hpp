// posing.hpp: SMPL-style posing of a BodyModel. Host side: Rodrigues, forward kinematics along the
// parent chain, the joint transforms A_j (canonical -> posed), shape/pose blend shapes and a plain
// CPU reference of linear blend skinning. Device side: BodyPoser skins batches of frames with
// kernels/body_pose.cl (FK stays on the host: J is 22-55).
//
// Conventions (method.md §3):
//   - poses are axis-angle per joint, joint 0 = global orientation; rotations are local to the parent.
//   - rest joints J = joint_regressor · (template + shapedirs·β) (shape-dependent, pose blend shapes
//     never move joints, as in SMPL).
//   - G_0 = [R_0 | J_0], G_j = G_parent · [R_j | J_j − J_parent];  A_j = [I | t] · G_j · [I | −J_j],
//     i.e. the global translation t is folded into every A_j, so posed = Σ_j w_j A_j · [v; 1].
//   - pose feature = flattened row-major (R_j − I) for j = 1..J−1 (P = 9(J−1)), as SMPL's 'lrotmin'.
//   - vertices: v = template + shapedirs·β + posedirs·feature, then LBS with T' = Σ w_j A_j.
//   - normals: rest normals (compute_vertex_normals) of the shaped template (no pose blend shapes),
//     n = normalize(R'·n̂) with R' the 3×3 block of T' (no inverse transpose, as the reference).
#pragma once

#include <array>
#include <vector>

#include "body/body_model.hpp"
#include "runtime/buffer.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::body {

// A batch of frames for one subject (one shape).
struct PoseBatch {
  int frames = 0;
  std::vector<float> poses;  // frames*J*3 axis-angle, radians
  std::vector<float> trans;  // frames*3 global translation; empty = zero
  std::vector<float> betas;  // shape coefficients (≤ model.num_shape, missing ones are 0); empty = mean shape
};

// Output of forward kinematics for a batch.
struct JointTransforms {
  int frames = 0;
  int joints = 0;
  std::vector<float> A;             // frames*J*16, row-major 4×4 canonical -> posed (translation included)
  std::vector<float> posed_joints;  // frames*J*3, joint positions after posing (= G_j translation + t)
  std::vector<float> rotations;     // frames*J*9, local rotation matrices R_j (row-major)
  std::vector<float> pose_feature;  // frames*9*(J−1), flattened (R_j − I) for j ≥ 1
};

// Posed meshes for a batch (host memory).
struct PosedMeshes {
  int frames = 0;
  int num_vertices = 0;
  std::vector<float> vertices;  // frames*V*3
  std::vector<float> normals;   // frames*V*3, unit length
};

// Rotation matrix (row-major 3×3) of an axis-angle vector (exact for small angles too).
std::array<float, 9> rodrigues(const float aa[3]);
// The inverse map: axis-angle of a rotation matrix (angle in [0, π]).
std::array<float, 3> rotation_to_axis_angle(const std::array<float, 9>& R);

// Checks batch sizes against the model and that poses/trans/betas are finite. Throws kInvalidSize /
// kInvalidValue naming the frame and joint ("poses: frame 3, joint 5 (left_knee): NaN/Inf").
void validate_pose_batch(const BodyModel& model, const PoseBatch& batch);

// Template plus shape blend shapes (V*3). `betas` may be shorter than num_shape (rest are zero).
std::vector<float> shaped_vertices(const BodyModel& model, const std::vector<float>& betas);
// Rest joints (J*3) of the shaped template: joint_regressor · shaped_vertices.
std::vector<float> shaped_joints(const BodyModel& model, const std::vector<float>& betas);

// Forward kinematics for every frame of the batch (validates it first).
JointTransforms forward_kinematics(const BodyModel& model, const PoseBatch& batch);

// CPU reference (Eigen): shape + pose blend shapes, LBS of vertices and normals, translation.
PosedMeshes pose_cpu(const BodyModel& model, const PoseBatch& batch);
// CPU reference of the zero-pose body with shape and pose blend shapes per frame (frames*V*3): the
// vertices LBS is applied to, i.e. the reference's canonical body b-hat (subj_body_v_cano_bs).
std::vector<float> rest_vertices_cpu(const BodyModel& model, const PoseBatch& batch);

// Device posing of one body model: uploads the model once, skins batches of frames on the device.
// Keeps its own host copy of the model (without posedirs, which stay on the device).
class BodyPoser {
 public:
  BodyPoser(Runtime& rt, const BodyModel& model);

  // Poses `batch` (FK on the host, blend shapes + skinning on the device). Writes frames*V*3 floats
  // into `vertices` and `normals` (reallocated when too small) and returns the joint transforms.
  // With `rest`, also the zero-pose vertices with shape and pose blend shapes (as rest_vertices_cpu).
  JointTransforms pose(const PoseBatch& batch, Buffer& vertices, Buffer& normals, Buffer* rest = nullptr);
  // Convenience: the same, read back to host memory.
  PosedMeshes pose_to_host(const PoseBatch& batch);

  const BodyModel& model() const { return model_; }  // posedirs empty (num_pose_basis kept)

 private:
  void update_shape(const std::vector<float>& betas);

  Runtime& rt_;
  BodyModel model_;
  Buffer shaped_, rest_normals_, posedirs_, weights_;
  Buffer transforms_, features_;
  std::vector<float> betas_;  // shape currently in shaped_ / rest_normals_
  bool have_shape_ = false;
};

}  // namespace skirt::body
