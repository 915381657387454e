// retarget.cpp: BVH -> BodyModel pose retargeting by matching bone directions (method in
// retarget.hpp) and the pose-sequence .npz format.
#include "body/retarget.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <string>

#include "base/error.hpp"
#include "io/npy.hpp"

namespace skirt::body {

namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3 = Eigen::Vector3d;

std::string strip_prefix(const std::string& name) {
  const size_t colon = name.rfind(':');
  return colon == std::string::npos ? name : name.substr(colon + 1);
}

Vec3 pos(const std::vector<float>& p, int j) { return Vec3(p[j * 3], p[j * 3 + 1], p[j * 3 + 2]); }

Mat3 mat(const float* r) {
  Mat3 m;
  for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = r[i];
  return m;
}

// The rotation taking unit vector a onto unit vector b with the smallest angle.
Mat3 minimal_rotation(const Vec3& a, const Vec3& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

// Best rotation R with R·from_i ≈ to_i (unit vectors), Kabsch; falls back to the minimal rotation of
// the mean direction when the set is (nearly) collinear.
Mat3 fit_rotation(const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
  if (from.size() == 1) return minimal_rotation(from[0], to[0]);
  Mat3 H = Mat3::Zero();
  Vec3 mf = Vec3::Zero(), mt = Vec3::Zero();
  for (size_t i = 0; i < from.size(); ++i) {
    H += from[i] * to[i].transpose();
    mf += from[i];
    mt += to[i];
  }
  Eigen::JacobiSVD<Mat3> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  if (svd.singularValues()[1] < 1e-3 * svd.singularValues()[0] && mf.norm() > 1e-9 && mt.norm() > 1e-9)
    return minimal_rotation(mf.normalized(), mt.normalized());
  const Mat3 U = svd.matrixU(), V = svd.matrixV();
  Mat3 D = Mat3::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1 : 1;
  return V * D * U.transpose();
}

// Rest-pose world positions of every BVH joint (all channels zero).
std::vector<float> bvh_rest_positions(const io::BvhClip& clip) {
  io::BvhClip rest = clip;
  rest.num_frames = 1;
  rest.motion.assign(clip.num_channels, 0.f);
  return io::global_positions(rest, 0);
}

}  // namespace

const std::vector<std::pair<std::string, std::vector<std::string>>>& cmu_joint_map() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> kMap = {
      {"pelvis", {"Hips", "hip", "Pelvis"}},
      {"left_hip", {"LeftUpLeg", "LeftHip", "lThigh"}},
      {"right_hip", {"RightUpLeg", "RightHip", "rThigh"}},
      {"spine1", {"LowerBack", "Spine", "Ab", "abdomen"}},
      {"left_knee", {"LeftLeg", "LeftKnee", "lShin"}},
      {"right_knee", {"RightLeg", "RightKnee", "rShin"}},
      {"spine2", {"Spine", "Spine1", "chest"}},
      {"left_ankle", {"LeftFoot", "LeftAnkle", "lFoot"}},
      {"right_ankle", {"RightFoot", "RightAnkle", "rFoot"}},
      {"spine3", {"Spine1", "Spine2", "Chest"}},
      {"left_foot", {"LeftToeBase", "LeftToe", "LeftToes"}},
      {"right_foot", {"RightToeBase", "RightToe", "RightToes"}},
      {"neck", {"Neck", "neck"}},
      {"left_collar", {"LeftCollar", "lCollar", "LeftShoulder"}},
      {"right_collar", {"RightCollar", "rCollar", "RightShoulder"}},
      {"head", {"Head", "head"}},
      {"left_shoulder", {"LeftArm", "LeftUpArm", "lShldr", "LeftShoulder"}},
      {"right_shoulder", {"RightArm", "RightUpArm", "rShldr", "RightShoulder"}},
      {"left_elbow", {"LeftForeArm", "LeftElbow", "lForeArm"}},
      {"right_elbow", {"RightForeArm", "RightElbow", "rForeArm"}},
      {"left_wrist", {"LeftHand", "LeftWrist", "lHand"}},
      {"right_wrist", {"RightHand", "RightWrist", "rHand"}},
      {"left_hand", {"LeftFingerBase", "LeftHandIndex1", "LFingers"}},
      {"right_hand", {"RightFingerBase", "RightHandIndex1", "RFingers"}},
  };
  return kMap;
}

std::vector<int> map_bvh_joints(const io::BvhClip& clip, const BodyModel& model) {
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < clip.joints.size(); ++i)
    if (!clip.joints[i].end_site) by_name.emplace(strip_prefix(clip.joints[i].name), static_cast<int>(i));
  std::map<std::string, const std::vector<std::string>*> table;
  for (const auto& e : cmu_joint_map()) table[e.first] = &e.second;
  std::vector<int> out(model.num_joints, -1);
  std::vector<bool> used(clip.joints.size(), false);
  for (int j = 0; j < model.num_joints; ++j) {
    if (j >= static_cast<int>(model.joint_names.size())) break;
    auto t = table.find(model.joint_names[j]);
    if (t == table.end()) continue;
    for (const std::string& cand : *t->second) {
      auto b = by_name.find(cand);
      if (b != by_name.end() && !used[b->second]) {
        out[j] = b->second;
        used[b->second] = true;
        break;
      }
    }
  }
  return out;
}

PoseBatch PoseSequence::batch(int first, int count, const std::vector<float>& betas) const {
  require(first >= 0 && count >= 0 && first + count <= frames, ErrorCode::kInvalidArgument,
          "pose sequence: frames [" + std::to_string(first) + ", " + std::to_string(first + count) + ") outside [0, " +
              std::to_string(frames) + ")");
  PoseBatch b;
  b.frames = count;
  b.poses.assign(poses.begin() + static_cast<size_t>(first) * joints * 3,
                 poses.begin() + static_cast<size_t>(first + count) * joints * 3);
  b.trans.assign(trans.begin() + static_cast<size_t>(first) * 3,
                 trans.begin() + static_cast<size_t>(first + count) * 3);
  b.betas = betas;
  return b;
}

PoseSequence retarget_bvh(const io::BvhClip& clip, const BodyModel& m, const RetargetOptions& opt) {
  const int J = m.num_joints;
  require(J > 0 && static_cast<int>(m.parents.size()) == J && m.rest_joints.size() == static_cast<size_t>(J) * 3,
          ErrorCode::kInvalidArgument, "retarget_bvh: model '" + m.name + "' lacks parents or rest joints");
  require(opt.stride >= 1, ErrorCode::kInvalidArgument, "retarget_bvh: stride must be >= 1");
  const std::vector<int> b = map_bvh_joints(clip, m);
  int mapped = 0;
  std::string missing;
  for (int j = 0; j < J; ++j) {
    mapped += b[j] >= 0;
    if (b[j] < 0 && j < static_cast<int>(m.joint_names.size())) missing += " " + m.joint_names[j];
  }
  require(b[0] >= 0 && mapped >= 10, ErrorCode::kInvalidArgument,
          "retarget_bvh: only " + std::to_string(mapped) + " of the model's " + std::to_string(J) +
              " joints map to BVH joints (unmapped:" + missing + "); the root must map");

  // Rest directions in both skeletons and the per-joint rest offsets Q_j. For each model bone j→c the
  // BVH end point is b(c), or its first descendant that does not sit on b(j) (zero-length bones).
  const std::vector<float> P = bvh_rest_positions(clip);
  const auto bvh_end = [&](int bj, int bc) {
    int c = bc;
    for (int guard = 0; guard < 16 && (pos(P, c) - pos(P, bj)).norm() < 1e-6; ++guard) {
      int next = -1;
      for (size_t k = 0; k < clip.joints.size() && next < 0; ++k)
        if (clip.joints[k].parent == c) next = static_cast<int>(k);
      if (next < 0) break;
      c = next;
    }
    return c;
  };
  struct Bone {
    Vec3 dm;  // model rest direction (unit)
    int end;  // BVH joint whose position ends the bone
  };
  std::vector<std::vector<Bone>> bones(J);
  std::vector<Mat3> Q(J, Mat3::Identity());
  for (int j = 0; j < J; ++j) {
    std::vector<Vec3> from, to;
    for (int c = j + 1; c < J; ++c) {
      if (m.parents[c] != j || b[c] < 0 || b[j] < 0) continue;
      const Vec3 dm = pos(m.rest_joints, c) - pos(m.rest_joints, j);
      const int end = bvh_end(b[j], b[c]);
      const Vec3 db = pos(P, end) - pos(P, b[j]);
      if (dm.norm() < 1e-9 || db.norm() < 1e-9) continue;
      bones[j].push_back({dm.normalized(), end});
      from.push_back(dm.normalized());
      to.push_back(db.normalized());
    }
    Q[j] = from.empty() ? (j > 0 ? Q[m.parents[j]] : Mat3::Identity()) : fit_rotation(from, to);
  }

  // Scale: y-extents of the mapped joints in both rest poses.
  double s = opt.scale;
  if (s <= 0) {
    double lo_m = 1e30, hi_m = -1e30, lo_b = 1e30, hi_b = -1e30;
    for (int j = 0; j < J; ++j) {
      if (b[j] < 0) continue;
      lo_m = std::min<double>(lo_m, m.rest_joints[j * 3 + 1]);
      hi_m = std::max<double>(hi_m, m.rest_joints[j * 3 + 1]);
      lo_b = std::min<double>(lo_b, P[b[j] * 3 + 1]);
      hi_b = std::max<double>(hi_b, P[b[j] * 3 + 1]);
    }
    require(hi_b - lo_b > 0 && hi_m - lo_m > 0, ErrorCode::kInvalidArgument,
            "retarget_bvh: the mapped joints have no vertical extent (is the BVH y-up?)");
    s = (hi_m - lo_m) / (hi_b - lo_b);
  }

  const int first = std::max(0, opt.first_frame);
  const int last =
      opt.num_frames < 0 ? clip.num_frames : std::min(clip.num_frames, first + opt.num_frames * opt.stride);
  PoseSequence seq;
  seq.joints = J;
  seq.frame_time = clip.frame_time * opt.stride;
  seq.parents = m.parents;
  Vec3 origin = Vec3::Zero();
  std::vector<Mat3> W(J);
  for (int f = first; f < last; f += opt.stride) {
    const float* row = clip.frame(f);
    for (int c = 0; c < clip.num_channels; ++c)
      if (!std::isfinite(row[c]))
        fail(ErrorCode::kInvalidValue,
             "retarget_bvh: frame " + std::to_string(f) + ", channel " + std::to_string(c) + ": NaN/Inf in the motion");
    const io::BvhPose bp = io::forward_kinematics(clip, f);
    for (int j = 0; j < J; ++j) {
      if (b[j] < 0) {
        W[j] = j > 0 ? W[m.parents[j]] : Mat3::Identity();
      } else {
        W[j] = mat(&bp.rotations[b[j] * 9]) * Q[j];
        // Intermediate BVH joints (e.g. CMU's Neck1) bend a model bone's BVH chord away from W·Q·d_m:
        // a small correction (minimal / Kabsch, so the BVH twist is kept) re-aims the bones at it.
        if (!bones[j].empty()) {
          std::vector<Vec3> from, to;
          for (const Bone& bone : bones[j]) {
            const Vec3 chord = pos(bp.positions, bone.end) - pos(bp.positions, b[j]);
            if (chord.norm() < 1e-12) continue;
            from.push_back(W[j] * bone.dm);
            to.push_back(chord.normalized());
          }
          if (!from.empty()) W[j] = fit_rotation(from, to) * W[j];
        }
      }
      const Mat3 local = j == 0 ? W[0] : Mat3(W[m.parents[j]].transpose() * W[j]);
      const Eigen::AngleAxisd aa(local);
      const Vec3 v = aa.axis() * aa.angle();
      for (int k = 0; k < 3; ++k) seq.poses.push_back(static_cast<float>(v[k]));
    }
    Vec3 hips = s * pos(bp.positions, b[0]);
    if (f == first && opt.center_xz) origin = Vec3(hips.x(), 0, hips.z());
    hips -= origin;
    for (int k = 0; k < 3; ++k) seq.trans.push_back(static_cast<float>(hips[k] - m.rest_joints[k]));
    ++seq.frames;
  }
  if (opt.ground && seq.frames > 0 && !m.vertices.empty()) {
    // The clip's lowest posed joint comes to rest at its rest-pose height above the soles, soles at y = 0.
    const JointTransforms jt = forward_kinematics(m, seq.batch(0, seq.frames));
    float low_posed = 1e30f, low_rest = 1e30f, sole = 1e30f;
    for (size_t i = 1; i < jt.posed_joints.size(); i += 3) low_posed = std::min(low_posed, jt.posed_joints[i]);
    for (int j = 0; j < J; ++j) low_rest = std::min(low_rest, m.rest_joints[j * 3 + 1]);
    for (size_t i = 1; i < m.vertices.size(); i += 3) sole = std::min(sole, m.vertices[i]);
    const float shift = (low_rest - sole) - low_posed;
    for (int f = 0; f < seq.frames; ++f) seq.trans[f * 3 + 1] += shift;
  }
  return seq;
}

void write_pose_sequence(const std::string& path, const PoseSequence& q) {
  require(q.frames >= 0 && q.joints > 0 && q.poses.size() == static_cast<size_t>(q.frames) * q.joints * 3 &&
              q.trans.size() == static_cast<size_t>(q.frames) * 3,
          ErrorCode::kInvalidSize,
          "write_pose_sequence: " + path + ": poses/trans sizes do not match frames and joints");
  std::map<std::string, io::NpyArray> a;
  a["poses"] = io::make_npy(q.poses, {static_cast<size_t>(q.frames), static_cast<size_t>(q.joints) * 3});
  a["trans"] = io::make_npy(q.trans, {static_cast<size_t>(q.frames), 3});
  a["frame_time"] = io::make_npy(std::vector<float>{q.frame_time}, {});
  if (!q.parents.empty()) {
    require(static_cast<int>(q.parents.size()) == q.joints, ErrorCode::kInvalidSize,
            "write_pose_sequence: " + path + ": parents must have one entry per joint");
    a["parents"] = io::make_npy(std::vector<int32_t>(q.parents.begin(), q.parents.end()), {q.parents.size()});
  }
  io::write_npz(path, a, true);
}

PoseSequence read_pose_sequence(const std::string& path) {
  const auto a = io::read_npz(path);
  auto get = [&](const std::string& key) -> const io::NpyArray& {
    auto it = a.find(key);
    if (it == a.end()) fail(ErrorCode::kFormat, path + ": missing entry '" + key + "'");
    return it->second;
  };
  auto finite = [&](const std::string& key, const std::vector<float>& v, size_t per_frame) {
    for (size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        fail(ErrorCode::kInvalidValue,
             path + ": entry '" + key + "': frame " + std::to_string(i / per_frame) + ": NaN/Inf");
  };
  const io::NpyArray& p = get("poses");
  if (p.shape.size() != 2 || p.shape[1] == 0 || p.shape[1] % 3 != 0)
    fail(
        ErrorCode::kFormat, path + ": entry 'poses': shape (" + [&] {
          std::string s;
          for (size_t i = 0; i < p.shape.size(); ++i) s += (i ? ", " : "") + std::to_string(p.shape[i]);
          return s;
        }() + "), expected (F, J*3)");
  PoseSequence q;
  q.frames = static_cast<int>(p.shape[0]);
  q.joints = static_cast<int>(p.shape[1] / 3);
  q.poses = p.to_float();
  finite("poses", q.poses, p.shape[1]);
  const io::NpyArray& t = get("trans");
  if (t.shape.size() != 2 || t.shape[0] != p.shape[0] || t.shape[1] != 3)
    fail(ErrorCode::kFormat, path + ": entry 'trans': expected (F=" + std::to_string(q.frames) + ", 3)");
  q.trans = t.to_float();
  finite("trans", q.trans, 3);
  if (a.count("frame_time")) {
    const io::NpyArray& ft = a.at("frame_time");
    if (ft.size() != 1) fail(ErrorCode::kFormat, path + ": entry 'frame_time': expected one number");
    q.frame_time = ft.to_float()[0];
  } else if (a.count("mocap_framerate")) {
    const io::NpyArray& fr = a.at("mocap_framerate");
    if (fr.size() != 1) fail(ErrorCode::kFormat, path + ": entry 'mocap_framerate': expected one number");
    q.frame_time = 1.f / fr.to_float()[0];
  } else {
    fail(ErrorCode::kFormat, path + ": missing entry 'frame_time' (or 'mocap_framerate')");
  }
  if (!(std::isfinite(q.frame_time) && q.frame_time > 0))
    fail(ErrorCode::kInvalidValue, path + ": frame time " + std::to_string(q.frame_time) + " is not positive");
  if (a.count("parents")) {
    const io::NpyArray& pa = a.at("parents");
    if (pa.size() != static_cast<size_t>(q.joints))
      fail(ErrorCode::kFormat, path + ": entry 'parents': " + std::to_string(pa.size()) + " entries for " +
                                   std::to_string(q.joints) + " joints");
    for (int64_t v : pa.to_int64()) q.parents.push_back(static_cast<int>(v));
  }
  return q;
}

}  // namespace skirt::body
