// posing.cpp: forward kinematics, blend shapes and linear blend skinning (CPU reference with Eigen,
// device batches through kernels/body_pose.cl). Conventions are in posing.hpp.
#include "body/posing.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "body/mesh_normals.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::body {

namespace {

using Mat3 = Eigen::Matrix<float, 3, 3, Eigen::RowMajor>;
using Mat4 = Eigen::Matrix<float, 4, 4, Eigen::RowMajor>;

std::string joint_label(const BodyModel& m, int j) {
  std::string s = "joint " + std::to_string(j);
  if (j < static_cast<int>(m.joint_names.size()) && !m.joint_names[j].empty()) s += " (" + m.joint_names[j] + ")";
  return s;
}

}  // namespace

std::array<float, 9> rodrigues(const float aa[3]) {
  const double x = aa[0], y = aa[1], z = aa[2];
  const double theta = std::sqrt(x * x + y * y + z * z);
  // sin(θ)/θ and (1−cos θ)/θ² with their Taylor series near 0, so tiny rotations stay exact.
  double a, b;
  if (theta < 1e-4) {
    const double t2 = theta * theta;
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    a = std::sin(theta) / theta;
    b = (1.0 - std::cos(theta)) / (theta * theta);
  }
  // R = I + a·K + b·K², K = [aa]×.
  const double K[9] = {0, -z, y, z, 0, -x, -y, x, 0};
  std::array<float, 9> R{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      double k2 = 0;
      for (int i = 0; i < 3; ++i) k2 += K[r * 3 + i] * K[i * 3 + c];
      R[r * 3 + c] = static_cast<float>((r == c ? 1.0 : 0.0) + a * K[r * 3 + c] + b * k2);
    }
  }
  return R;
}

std::array<float, 3> rotation_to_axis_angle(const std::array<float, 9>& R) {
  Eigen::Matrix3d M;
  for (int i = 0; i < 9; ++i) M(i / 3, i % 3) = R[i];
  Eigen::AngleAxisd aa(M);
  Eigen::Vector3d v = aa.axis() * aa.angle();
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

void validate_pose_batch(const BodyModel& m, const PoseBatch& b) {
  const int J = m.num_joints;
  require(b.frames >= 0, ErrorCode::kInvalidArgument, "pose batch: negative frame count");
  require(b.poses.size() == static_cast<size_t>(b.frames) * J * 3, ErrorCode::kInvalidSize,
          "pose batch: poses has " + std::to_string(b.poses.size()) +
              " floats, expected frames*J*3 = " + std::to_string(static_cast<size_t>(b.frames) * J * 3));
  require(b.trans.empty() || b.trans.size() == static_cast<size_t>(b.frames) * 3, ErrorCode::kInvalidSize,
          "pose batch: trans has " + std::to_string(b.trans.size()) +
              " floats, expected frames*3 = " + std::to_string(b.frames * 3));
  require(static_cast<int>(b.betas.size()) <= m.num_shape, ErrorCode::kInvalidSize,
          "pose batch: " + std::to_string(b.betas.size()) + " betas but the model '" + m.name + "' has " +
              std::to_string(m.num_shape) + " shape coefficients");
  for (int f = 0; f < b.frames; ++f) {
    for (int j = 0; j < J; ++j) {
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(b.poses[(static_cast<size_t>(f) * J + j) * 3 + k]))
          fail(ErrorCode::kInvalidValue,
               "poses: frame " + std::to_string(f) + ", " + joint_label(m, j) + ": NaN/Inf in the axis-angle");
      }
    }
    for (int k = 0; k < 3 && !b.trans.empty(); ++k) {
      if (!std::isfinite(b.trans[f * 3 + k]))
        fail(ErrorCode::kInvalidValue, "trans: frame " + std::to_string(f) + ": NaN/Inf in the translation");
    }
  }
  for (size_t s = 0; s < b.betas.size(); ++s) {
    if (!std::isfinite(b.betas[s]))
      fail(ErrorCode::kInvalidValue, "betas: coefficient " + std::to_string(s) + ": NaN/Inf");
  }
}

std::vector<float> shaped_vertices(const BodyModel& m, const std::vector<float>& betas) {
  std::vector<float> v = m.vertices;
  const int S = m.num_shape, nb = static_cast<int>(betas.size());
  if (nb == 0) return v;
  require(nb <= S && m.shapedirs.size() == static_cast<size_t>(m.num_vertices) * 3 * S, ErrorCode::kInvalidSize,
          "shaped_vertices: " + std::to_string(nb) + " betas for a model with " + std::to_string(S) +
              " shape coefficients");
  for (size_t i = 0; i < v.size(); ++i) {
    const float* d = &m.shapedirs[i * S];
    double acc = 0;
    for (int s = 0; s < nb; ++s) acc += static_cast<double>(d[s]) * betas[s];
    v[i] += static_cast<float>(acc);
  }
  return v;
}

std::vector<float> shaped_joints(const BodyModel& m, const std::vector<float>& betas) {
  const int J = m.num_joints, V = m.num_vertices;
  if (betas.empty() && m.rest_joints.size() == static_cast<size_t>(J) * 3) return m.rest_joints;
  require(m.joint_regressor.size() == static_cast<size_t>(J) * V, ErrorCode::kInvalidSize,
          "shaped_joints: model '" + m.name + "' has no J*V joint regressor");
  const std::vector<float> v = shaped_vertices(m, betas);
  std::vector<float> out(static_cast<size_t>(J) * 3, 0.f);
  for (int j = 0; j < J; ++j) {
    double acc[3] = {0, 0, 0};
    const float* r = &m.joint_regressor[static_cast<size_t>(j) * V];
    for (int i = 0; i < V; ++i) {
      if (r[i] == 0.f) continue;
      for (int k = 0; k < 3; ++k) acc[k] += static_cast<double>(r[i]) * v[i * 3 + k];
    }
    for (int k = 0; k < 3; ++k) out[j * 3 + k] = static_cast<float>(acc[k]);
  }
  return out;
}

JointTransforms forward_kinematics(const BodyModel& m, const PoseBatch& b) {
  validate_pose_batch(m, b);
  const int J = m.num_joints;
  require(static_cast<int>(m.parents.size()) == J, ErrorCode::kInvalidSize,
          "forward_kinematics: model '" + m.name + "' has " + std::to_string(m.parents.size()) + " parents for " +
              std::to_string(J) + " joints");
  for (int j = 0; j < J; ++j) {
    const int p = m.parents[j];
    require(j == 0 ? p == -1 : (p >= 0 && p < j), ErrorCode::kInvalidArgument,
            "forward_kinematics: model '" + m.name + "': " + joint_label(m, j) + " has parent " + std::to_string(p) +
                " (the tree must be topologically ordered with the root first)");
  }
  const std::vector<float> rest = shaped_joints(m, b.betas);
  JointTransforms out;
  out.frames = b.frames;
  out.joints = J;
  out.A.resize(static_cast<size_t>(b.frames) * J * 16);
  out.posed_joints.resize(static_cast<size_t>(b.frames) * J * 3);
  out.rotations.resize(static_cast<size_t>(b.frames) * J * 9);
  out.pose_feature.resize(static_cast<size_t>(b.frames) * 9 * (J - 1));
  std::vector<Mat4> G(J);
  for (int f = 0; f < b.frames; ++f) {
    Eigen::Vector3f t = Eigen::Vector3f::Zero();
    if (!b.trans.empty()) t = Eigen::Vector3f(b.trans[f * 3], b.trans[f * 3 + 1], b.trans[f * 3 + 2]);
    for (int j = 0; j < J; ++j) {
      const std::array<float, 9> r = rodrigues(&b.poses[(static_cast<size_t>(f) * J + j) * 3]);
      const Mat3 R = Eigen::Map<const Mat3>(r.data());
      std::copy(r.begin(), r.end(), &out.rotations[(static_cast<size_t>(f) * J + j) * 9]);
      if (j > 0) {
        float* pf = &out.pose_feature[(static_cast<size_t>(f) * (J - 1) + (j - 1)) * 9];
        for (int i = 0; i < 9; ++i) pf[i] = r[i] - (i % 4 == 0 ? 1.f : 0.f);
      }
      // Local transform: rotation about the joint, offset from the parent joint.
      Mat4 L = Mat4::Identity();
      L.block<3, 3>(0, 0) = R;
      Eigen::Vector3f Jj(rest[j * 3], rest[j * 3 + 1], rest[j * 3 + 2]);
      const int p = m.parents[j];
      if (p < 0) {
        L.block<3, 1>(0, 3) = Jj;
        G[j] = L;
      } else {
        L.block<3, 1>(0, 3) = Jj - Eigen::Vector3f(rest[p * 3], rest[p * 3 + 1], rest[p * 3 + 2]);
        G[j] = G[p] * L;
      }
      Mat4 A = G[j];
      A.block<3, 1>(0, 3) = G[j].block<3, 1>(0, 3) - G[j].block<3, 3>(0, 0) * Jj + t;
      Eigen::Map<Mat4>(&out.A[(static_cast<size_t>(f) * J + j) * 16]) = A;
      for (int k = 0; k < 3; ++k) out.posed_joints[(static_cast<size_t>(f) * J + j) * 3 + k] = G[j](k, 3) + t[k];
    }
  }
  return out;
}

PosedMeshes pose_cpu(const BodyModel& m, const PoseBatch& b) {
  const JointTransforms jt = forward_kinematics(m, b);
  const int V = m.num_vertices, J = m.num_joints, P = m.num_pose_basis;
  require(m.weights.size() == static_cast<size_t>(V) * J, ErrorCode::kInvalidSize,
          "pose_cpu: model '" + m.name + "' has no V*J skinning weights");
  const bool pose_bs = P > 0;
  if (pose_bs)
    require(P == 9 * (J - 1) && m.posedirs.size() == static_cast<size_t>(V) * 3 * P, ErrorCode::kInvalidSize,
            "pose_cpu: model '" + m.name + "': posedirs must be V*3*9(J-1)");
  const std::vector<float> shaped = shaped_vertices(m, b.betas);
  std::vector<float> rest_n;
  compute_vertex_normals(shaped, m.faces, rest_n);
  PosedMeshes out;
  out.frames = b.frames;
  out.num_vertices = V;
  out.vertices.resize(static_cast<size_t>(b.frames) * V * 3);
  out.normals.resize(out.vertices.size());
  for (int f = 0; f < b.frames; ++f) {
    const float* A = &jt.A[static_cast<size_t>(f) * J * 16];
    const float* feat = &jt.pose_feature[static_cast<size_t>(f) * 9 * (J - 1)];
    for (int i = 0; i < V; ++i) {
      Eigen::Vector3f v(shaped[i * 3], shaped[i * 3 + 1], shaped[i * 3 + 2]);
      if (pose_bs) {
        const float* d = &m.posedirs[static_cast<size_t>(i) * 3 * P];
        for (int k = 0; k < 3; ++k)
          v[k] += Eigen::Map<const Eigen::VectorXf>(d + k * P, P).dot(Eigen::Map<const Eigen::VectorXf>(feat, P));
      }
      Mat4 T = Mat4::Zero();
      for (int j = 0; j < J; ++j) {
        const float w = m.weights[static_cast<size_t>(i) * J + j];
        if (w != 0.f) T += w * Eigen::Map<const Mat4>(A + j * 16);
      }
      const Eigen::Vector3f pv = T.block<3, 3>(0, 0) * v + T.block<3, 1>(0, 3);
      Eigen::Vector3f pn = T.block<3, 3>(0, 0) * Eigen::Vector3f(rest_n[i * 3], rest_n[i * 3 + 1], rest_n[i * 3 + 2]);
      const float len = pn.norm();
      if (len > 0) pn /= len;
      for (int k = 0; k < 3; ++k) {
        out.vertices[(static_cast<size_t>(f) * V + i) * 3 + k] = pv[k];
        out.normals[(static_cast<size_t>(f) * V + i) * 3 + k] = pn[k];
      }
    }
  }
  return out;
}

std::vector<float> rest_vertices_cpu(const BodyModel& m, const PoseBatch& b) {
  const JointTransforms jt = forward_kinematics(m, b);
  const int V = m.num_vertices, P = m.num_pose_basis;
  const bool pose_bs = P > 0;
  if (pose_bs)
    require(P == 9 * (m.num_joints - 1) && m.posedirs.size() == static_cast<size_t>(V) * 3 * P, ErrorCode::kInvalidSize,
            "rest_vertices_cpu: model '" + m.name + "': posedirs must be V*3*9(J-1)");
  const std::vector<float> shaped = shaped_vertices(m, b.betas);
  std::vector<float> out(static_cast<size_t>(b.frames) * V * 3);
  for (int f = 0; f < b.frames; ++f) {
    const float* feat = pose_bs ? &jt.pose_feature[static_cast<size_t>(f) * P] : nullptr;
    for (int i = 0; i < V; ++i)
      for (int k = 0; k < 3; ++k) {
        double x = shaped[i * 3 + k];
        if (pose_bs) {
          const float* d = &m.posedirs[(static_cast<size_t>(i) * 3 + k) * P];
          for (int p = 0; p < P; ++p) x += double(d[p]) * feat[p];
        }
        out[(static_cast<size_t>(f) * V + i) * 3 + k] = static_cast<float>(x);
      }
  }
  return out;
}

// ---- device ----

BodyPoser::BodyPoser(Runtime& rt, const BodyModel& model) : rt_(rt), model_(model) {
  const int V = model.num_vertices, J = model.num_joints, P = model.num_pose_basis;
  require(V > 0 && J > 0 && model.vertices.size() == static_cast<size_t>(V) * 3, ErrorCode::kInvalidSize,
          "BodyPoser: model '" + model.name + "' has no V*3 template");
  require(model.weights.size() == static_cast<size_t>(V) * J, ErrorCode::kInvalidSize,
          "BodyPoser: model '" + model.name + "' has no V*J skinning weights");
  require(P == 0 || (P == 9 * (J - 1) && model.posedirs.size() == static_cast<size_t>(V) * 3 * P),
          ErrorCode::kInvalidSize, "BodyPoser: model '" + model.name + "': posedirs must be V*3*9(J-1)");
  // Device layouts are vertex-minor ([j][v], [p][xyz][v]) so neighbouring work-items read neighbouring floats.
  std::vector<float> wt(static_cast<size_t>(V) * J);
  for (int v = 0; v < V; ++v)
    for (int j = 0; j < J; ++j) wt[static_cast<size_t>(j) * V + v] = model.weights[static_cast<size_t>(v) * J + j];
  weights_ = Buffer::from(rt, wt);
  if (P > 0) {
    std::vector<float> pt(static_cast<size_t>(V) * 3 * P);
    for (int v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k)
        for (int p = 0; p < P; ++p)
          pt[(static_cast<size_t>(p) * 3 + k) * V + v] = model.posedirs[(static_cast<size_t>(v) * 3 + k) * P + p];
    posedirs_ = Buffer::from(rt, pt);
  } else {
    posedirs_ = Buffer(rt, sizeof(float));
  }
  // Host copy for FK and shape blend shapes; the pose blend shapes live on the device only.
  model_.posedirs.clear();
  model_.posedirs.shrink_to_fit();
  shaped_ = Buffer(rt, static_cast<size_t>(V) * 3 * sizeof(float));
  rest_normals_ = Buffer(rt, static_cast<size_t>(V) * 3 * sizeof(float));
}

void BodyPoser::update_shape(const std::vector<float>& betas) {
  if (have_shape_ && betas == betas_) return;
  const std::vector<float> v = shaped_vertices(model_, betas);
  std::vector<float> n;
  compute_vertex_normals(v, model_.faces, n);
  shaped_.write(rt_, v.data(), v.size() * sizeof(float));
  rest_normals_.write(rt_, n.data(), n.size() * sizeof(float));
  betas_ = betas;
  have_shape_ = true;
}

JointTransforms BodyPoser::pose(const PoseBatch& batch, Buffer& vertices, Buffer& normals, Buffer* rest) {
  JointTransforms jt = forward_kinematics(model_, batch);
  const int V = model_.num_vertices, J = model_.num_joints, P = model_.num_pose_basis, F = batch.frames;
  const size_t out_bytes = static_cast<size_t>(F) * V * 3 * sizeof(float);
  if (!vertices || vertices.bytes() < out_bytes) vertices = Buffer(rt_, out_bytes);
  if (!normals || normals.bytes() < out_bytes) normals = Buffer(rt_, out_bytes);
  if (rest && (!*rest || rest->bytes() < out_bytes)) *rest = Buffer(rt_, out_bytes);
  if (F == 0) return jt;
  update_shape(batch.betas);
  // Upload the 3×4 part of every A_j (the last row is always 0 0 0 1) and the pose features.
  std::vector<float> a34(static_cast<size_t>(F) * J * 12);
  for (size_t i = 0; i < static_cast<size_t>(F) * J; ++i) std::copy_n(&jt.A[i * 16], 12, &a34[i * 12]);
  if (transforms_.bytes() < a34.size() * sizeof(float)) transforms_ = Buffer(rt_, a34.size() * sizeof(float));
  transforms_.write(rt_, a34.data(), a34.size() * sizeof(float));
  // Pose features regrouped as [group of 4 frames][p][frame in group], zero-padded (float4 loads).
  const int G = (F + 3) / 4;
  if (P > 0) {
    std::vector<float> fg(static_cast<size_t>(G) * P * 4, 0.f);
    for (int f = 0; f < F; ++f)
      for (int p = 0; p < P; ++p)
        fg[(static_cast<size_t>(f / 4) * P + p) * 4 + f % 4] = jt.pose_feature[static_cast<size_t>(f) * P + p];
    if (features_.bytes() < fg.size() * sizeof(float)) features_ = Buffer(rt_, fg.size() * sizeof(float));
    features_.write(rt_, fg.data(), fg.size() * sizeof(float));
  } else if (!features_) {
    features_ = Buffer(rt_, sizeof(float));
  }
  cl_kernel k = rt_.kernel("body_pose", "skirt_body_pose_skin");
  set_args(k, cl_int(V), cl_int(J), cl_int(P), cl_int(F), shaped_, rest_normals_, posedirs_, features_, weights_,
           transforms_, vertices, normals, cl_int(rest != nullptr), rest ? *rest : vertices);
  launch2d(rt_, k, static_cast<size_t>(V), static_cast<size_t>(G), 64, 1);
  return jt;
}

PosedMeshes BodyPoser::pose_to_host(const PoseBatch& batch) {
  Buffer v, n;
  pose(batch, v, n);
  PosedMeshes out;
  out.frames = batch.frames;
  out.num_vertices = model_.num_vertices;
  out.vertices.resize(static_cast<size_t>(batch.frames) * model_.num_vertices * 3);
  out.normals.resize(out.vertices.size());
  if (!out.vertices.empty()) {
    v.read(rt_, out.vertices.data(), out.vertices.size() * sizeof(float));
    n.read(rt_, out.normals.data(), out.normals.size() * sizeof(float));
  }
  return out;
}

}  // namespace skirt::body
