// motion.cpp: the procedural motion cycle (walk, turn, step apart, kick), BVH-driven motion through
// body/retarget.hpp, and the settling lead-in. Joint angles are built as small Euler compositions per
// joint and converted to axis-angle; every segment is enveloped so it starts and ends neutral.
#include "synth/motion.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include "base/error.hpp"
#include "base/rng.hpp"
#include "body/posing.hpp"
#include "body/retarget.hpp"
#include "io/bvh.hpp"

namespace skirt::synth {

namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kDeg = kPi / 180.f;

using Mat3 = std::array<float, 9>;

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[i * 3 + j] = a[i * 3] * b[j] + a[i * 3 + 1] * b[3 + j] + a[i * 3 + 2] * b[6 + j];
  return r;
}

Mat3 axis_rot(int axis, float angle) {
  float aa[3] = {0, 0, 0};
  aa[axis] = angle;
  return body::rodrigues(aa);
}

// R = Rx(x) · Ry(y) · Rz(z): z applied first (e.g. lowering an arm), then y, then x (swing).
Mat3 euler_xyz(float x, float y, float z) { return mul(axis_rot(0, x), mul(axis_rot(1, y), axis_rot(2, z))); }

float smoothstep(float a, float b, float x) {
  const float t = std::clamp((x - a) / (b - a), 0.f, 1.f);
  return t * t * (3.f - 2.f * t);
}

// 0 at both ends of [0, T], 1 in the middle, with `ramp`-second smooth transitions.
float envelope(float t, float T, float ramp) {
  ramp = std::min(ramp, 0.5f * T);
  return smoothstep(0.f, ramp, t) * (1.f - smoothstep(T - ramp, T, t));
}

// Joint indices of the SMPL names the programs drive.
struct Joints {
  int pelvis, lhip, rhip, spine1, lknee, rknee, spine2, lankle, rankle, spine3, neck, head, lshoulder, rshoulder,
      lelbow, relbow, lcollar, rcollar;
};

Joints find_joints(const body::BodyModel& m) {
  std::map<std::string, int> idx;
  for (size_t j = 0; j < m.joint_names.size(); ++j) idx[m.joint_names[j]] = static_cast<int>(j);
  auto get = [&](const char* name) {
    auto it = idx.find(name);
    if (it == idx.end())
      fail(ErrorCode::kInvalidArgument, std::string("procedural motion: body model '") + m.name +
                                            "' has no joint named '" + name + "' (SMPL joint names required)");
    return it->second;
  };
  return {get("pelvis"),      get("left_hip"),    get("right_hip"),     get("spine1"),         get("left_knee"),
          get("right_knee"),  get("spine2"),      get("left_ankle"),    get("right_ankle"),    get("spine3"),
          get("neck"),        get("head"),        get("left_shoulder"), get("right_shoulder"), get("left_elbow"),
          get("right_elbow"), get("left_collar"), get("right_collar")};
}

// Euler angles (x, y, z) per joint for one instant, plus root motion.
struct Frame {
  std::vector<std::array<float, 3>> e;  // per joint
  float heading_rate = 0.f;             // rad/s about +y
  float speed = 0.f;                    // forward m/s along the heading
  float side_offset = 0.f;              // lateral pelvis shift (m, body frame +x)
  float drop = 0.f;                     // pelvis lowering (m)
};

void neutral(const Joints& J, Frame& f) {
  // Arms hang at the sides (T-pose arms along ±x lowered by ~72°), elbows slightly bent.
  f.e[J.lshoulder] = {0.f, 0.f, -72.f * kDeg};
  f.e[J.rshoulder] = {0.f, 0.f, 72.f * kDeg};
  f.e[J.lelbow] = {0.f, -8.f * kDeg, 0.f};
  f.e[J.relbow] = {0.f, 8.f * kDeg, 0.f};
}

void add(std::array<float, 3>& a, float x, float y, float z, float s) {
  a[0] += s * x;
  a[1] += s * y;
  a[2] += s * z;
}

// Walk cycle at phase `ph` (radians), scaled by `s` (envelope × amplitude).
void walk(const Joints& J, float ph, float s, Frame& f) {
  const float hip = 24.f * kDeg, knee = 45.f * kDeg, arm = 18.f * kDeg;
  const float sp = std::sin(ph), cp = std::cos(ph);
  // Negative x rotation moves a leg forward (+z); knees bend with positive x during each leg's swing.
  add(f.e[J.lhip], -hip * sp, 0, 0, s);
  add(f.e[J.rhip], hip * sp, 0, 0, s);
  add(f.e[J.lknee], knee * std::pow(std::max(0.f, cp), 1.5f) + 5.f * kDeg, 0, 0, s);
  add(f.e[J.rknee], knee * std::pow(std::max(0.f, -cp), 1.5f) + 5.f * kDeg, 0, 0, s);
  add(f.e[J.lankle], 8.f * kDeg * sp, 0, 0, s);
  add(f.e[J.rankle], -8.f * kDeg * sp, 0, 0, s);
  // Arms swing against the legs; the trunk twists a little.
  add(f.e[J.lshoulder], arm * sp, 0, 0, s);
  add(f.e[J.rshoulder], -arm * sp, 0, 0, s);
  add(f.e[J.lelbow], 0, -10.f * kDeg * (1.f + sp) * 0.5f, 0, s);
  add(f.e[J.relbow], 0, 10.f * kDeg * (1.f - sp) * 0.5f, 0, s);
  add(f.e[J.pelvis], 0, 5.f * kDeg * sp, 0, s);
  add(f.e[J.spine2], 0, -4.f * kDeg * sp, 0, s);
  add(f.e[J.spine3], 0, -3.f * kDeg * sp, 0, s);
  f.drop += s * 0.012f * (1.f - std::cos(2.f * ph)) * 0.5f;
}

Frame segment_frame(const Joints& J, int num_joints, const MotionSegment& seg, float t) {
  Frame f;
  f.e.assign(num_joints, {0.f, 0.f, 0.f});
  neutral(J, f);
  const float T = seg.seconds;
  const float a = seg.amplitude;
  const float side = seg.side >= 0 ? 1.f : -1.f;
  switch (seg.kind) {
    case MotionKind::kWalk:
    case MotionKind::kTurn: {
      const float env = envelope(t, T, 0.5f);
      // Phase integrates the cadence under the envelope so the start is at rest.
      const float ph = 2.f * kPi * seg.cadence * t;
      walk(J, ph, env * a, f);
      const float stride = seg.kind == MotionKind::kWalk ? 0.55f : 0.35f;  // metres per half cycle
      f.speed = env * a * stride * 2.f * seg.cadence;
      if (seg.kind == MotionKind::kTurn) {
        // Heading changes by side·90° with a smooth (bell-shaped) rate.
        const float w = envelope(t, T, 0.5f * T);
        f.heading_rate = side * (0.5f * kPi) * w * 2.f / T;
      }
      break;
    }
    case MotionKind::kStepApart: {
      // Shift onto the other leg, open the stepping leg, hold a wide stance with a slight squat, close.
      const float open = envelope(t, T, 0.35f * T);
      const float abd = 18.f * kDeg * a * open;
      // The leg on `side` steps out first: its ramp is shorter, so it opens earlier and wider.
      const float lead_open = envelope(t, T, 0.25f * T);
      const float abd_lead = 18.f * kDeg * a * lead_open, abd_other = 0.8f * abd;
      add(f.e[J.lhip], 0, 0, side > 0 ? abd_lead : abd_other, 1.f);
      add(f.e[J.rhip], 0, 0, -(side < 0 ? abd_lead : abd_other), 1.f);
      const float squat = 0.6f * open * a;
      add(f.e[J.lhip], -20.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.rhip], -20.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.lknee], 38.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.rknee], 38.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.lankle], -18.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.rankle], -18.f * kDeg * squat, 0, 0, 1.f);
      add(f.e[J.spine1], 12.f * kDeg * squat, 0, 0, 1.f);  // lean the trunk forward against the squat
      // Arms lift out for balance.
      add(f.e[J.lshoulder], 0, 0, 25.f * kDeg * open, 1.f);
      add(f.e[J.rshoulder], 0, 0, -25.f * kDeg * open, 1.f);
      const float shift = std::sin(kPi * std::clamp(t / T, 0.f, 1.f) * 2.f) * 0.04f * a;
      f.side_offset = shift * side;
      f.drop = 0.95f * (1.f - std::cos(abd)) + 0.09f * squat;
      break;
    }
    case MotionKind::kKick: {
      // `cadence` kicks, alternating legs from `side`; each: chamber, extend, retract.
      const int n = std::max(1, static_cast<int>(std::lround(seg.cadence)));
      const float per = T / n;
      const int k = std::min(n - 1, static_cast<int>(t / per));
      const float u = (t - k * per) / per;  // 0..1 within this kick
      const float leg = (k % 2 == 0) ? side : -side;
      const float lift = envelope(u, 1.f, 0.4f);
      const float extend = envelope(u, 1.f, 0.25f) * smoothstep(0.3f, 0.55f, u) * (1.f - smoothstep(0.6f, 0.85f, u));
      const float hip = -(45.f + 25.f * extend) * kDeg * lift * a;
      const float knee = (85.f * (1.f - extend) + 10.f) * kDeg * lift * a;
      int kh = leg > 0 ? J.lhip : J.rhip, kk = leg > 0 ? J.lknee : J.rknee;
      int sh = leg > 0 ? J.rhip : J.lhip, sk = leg > 0 ? J.rknee : J.lknee;
      add(f.e[kh], hip, 0, 0, 1.f);
      add(f.e[kk], knee, 0, 0, 1.f);
      add(f.e[sh], -8.f * kDeg * lift, 0, 0, 1.f);
      add(f.e[sk], 12.f * kDeg * lift, 0, 0, 1.f);
      add(f.e[J.spine1], -8.f * kDeg * lift * a, 0, 0, 1.f);  // lean back as the leg rises
      // Arms counter the kick.
      add(f.e[J.lshoulder], (leg > 0 ? 25.f : -25.f) * kDeg * lift, 0, 15.f * kDeg * lift, 1.f);
      add(f.e[J.rshoulder], (leg > 0 ? -25.f : 25.f) * kDeg * lift, 0, -15.f * kDeg * lift, 1.f);
      f.drop = 0.02f * lift;
      break;
    }
  }
  return f;
}

}  // namespace

const char* motion_kind_name(MotionKind kind) {
  switch (kind) {
    case MotionKind::kWalk:
      return "walk";
    case MotionKind::kTurn:
      return "turn";
    case MotionKind::kStepApart:
      return "step_apart";
    case MotionKind::kKick:
      return "kick";
  }
  return "?";
}

const char* split_name(Split split) { return split == Split::kTrain ? "train" : "test"; }

float floor_offset(const body::BodyModel& model) {
  float lo = 1e30f;
  for (int v = 0; v < model.num_vertices; ++v) lo = std::min(lo, model.vertices[v * 3 + 1]);
  return model.num_vertices > 0 ? -lo : 0.f;
}

std::vector<MotionSegment> default_program(Split split, int frames, float fps, uint32_t seed) {
  require(frames > 0 && fps > 0.f, ErrorCode::kInvalidArgument, "default_program: frames and fps must be positive");
  Rng rng(seed * 2654435761u + (split == Split::kTrain ? 17u : 91u));
  auto jitter = [&](float v, float rel) { return v * (1.f + rel * (2.f * rng.uniform() - 1.f)); };
  std::vector<MotionSegment> p;
  const int side = rng.uniform() < 0.5f ? 1 : -1;
  if (split == Split::kTrain) {
    p.push_back({MotionKind::kWalk, 0.30f, jitter(1.f, 0.1f), jitter(0.9f, 0.08f), side});
    p.push_back({MotionKind::kTurn, 0.22f, jitter(0.9f, 0.1f), jitter(0.85f, 0.08f), side});
    p.push_back({MotionKind::kStepApart, 0.26f, jitter(1.f, 0.1f), 1.f, -side});
    p.push_back({MotionKind::kWalk, 0.22f, jitter(0.8f, 0.1f), jitter(0.8f, 0.08f), side});
  } else {
    p.push_back({MotionKind::kKick, 0.40f, jitter(1.f, 0.1f), 2.f, side});
    p.push_back({MotionKind::kTurn, 0.30f, jitter(1.1f, 0.1f), jitter(1.0f, 0.08f), -side});
    p.push_back({MotionKind::kWalk, 0.30f, jitter(1.15f, 0.1f), jitter(1.1f, 0.08f), -side});
  }
  // Fractions of the requested length -> seconds (the last segment absorbs rounding).
  const float total = frames / fps;
  float used = 0.f;
  for (size_t i = 0; i < p.size(); ++i) {
    p[i].seconds = i + 1 < p.size() ? std::round(p[i].seconds * total * fps) / fps : total - used;
    p[i].seconds = std::max(p[i].seconds, 1.f / fps);  // very short requests: make_motion truncates
    used += p[i].seconds;
  }
  return p;
}

Motion procedural_motion(const body::BodyModel& model, const std::vector<MotionSegment>& program, float fps) {
  require(fps > 0.f && std::isfinite(fps), ErrorCode::kInvalidArgument, "procedural_motion: fps must be positive");
  require(!program.empty(), ErrorCode::kInvalidArgument, "procedural_motion: empty program");
  const Joints J = find_joints(model);
  const int nj = model.num_joints;
  Motion m;
  m.joints = nj;
  m.fps = fps;
  m.source = "procedural";
  const float dt = 1.f / fps;
  const float y0 = floor_offset(model);
  float heading = 0.f, px = 0.f, pz = 0.f;
  for (const MotionSegment& seg : program) {
    require(seg.seconds > 0.f && std::isfinite(seg.seconds) && seg.amplitude >= 0.f && seg.cadence > 0.f,
            ErrorCode::kInvalidArgument,
            std::string("procedural_motion: segment '") + motion_kind_name(seg.kind) +
                "': seconds and cadence must be positive, amplitude non-negative");
    const int n = std::max(1, static_cast<int>(std::lround(seg.seconds * fps)));
    for (int i = 0; i < n; ++i) {
      const float t = (i + 0.5f) * dt;
      Frame f = segment_frame(J, nj, seg, t);
      heading += f.heading_rate * dt;
      px += std::sin(heading) * f.speed * dt;
      pz += std::cos(heading) * f.speed * dt;
      for (int j = 0; j < nj; ++j) {
        Mat3 R = euler_xyz(f.e[j][0], f.e[j][1], f.e[j][2]);
        if (j == J.pelvis) R = mul(axis_rot(1, heading), R);
        auto aa = body::rotation_to_axis_angle(R);
        m.poses.insert(m.poses.end(), aa.begin(), aa.end());
      }
      const float ox = std::cos(heading) * f.side_offset, oz = -std::sin(heading) * f.side_offset;
      m.trans.insert(m.trans.end(), {px + ox, y0 - f.drop, pz + oz});
      m.label.push_back(motion_kind_name(seg.kind));
      ++m.frames;
    }
  }
  return m;
}

bool bvh_motion(const body::BodyModel& model, Split split, int frames, float fps, const BvhMotionOptions& options,
                Motion* out) {
  const std::string& path = split == Split::kTrain ? options.train_clip : options.test_clip;
  if (!std::filesystem::exists(path)) return false;
  require(frames > 0 && fps > 0.f, ErrorCode::kInvalidArgument, "bvh_motion: frames and fps must be positive");
  io::BvhClip clip = io::read_bvh(path);
  require(clip.frame_time > 0.f && clip.num_frames > 0, ErrorCode::kFormat, path + ": no motion frames");
  body::RetargetOptions ro;
  ro.stride = std::max(1, static_cast<int>(std::lround(1.f / (fps * clip.frame_time))));
  ro.first_frame = std::min(clip.num_frames - 1, static_cast<int>(std::lround(options.skip_seconds / clip.frame_time)));
  ro.num_frames = std::min((clip.num_frames - ro.first_frame) / ro.stride, frames);  // output frames
  body::PoseSequence seq = body::retarget_bvh(clip, model, ro);
  Motion m;
  m.frames = seq.frames;
  m.joints = seq.joints;
  m.fps = 1.f / seq.frame_time;
  m.poses = std::move(seq.poses);
  m.trans = std::move(seq.trans);
  m.label.assign(m.frames, "bvh:" + std::filesystem::path(path).filename().string());
  m.source = "bvh:" + path;
  *out = std::move(m);
  return true;
}

Motion make_motion(const body::BodyModel& model, Split split, int frames, float fps, uint32_t seed, bool use_bvh,
                   const BvhMotionOptions& bvh) {
  Motion m;
  if (use_bvh && bvh_motion(model, split, frames, fps, bvh, &m)) return m;
  m = procedural_motion(model, default_program(split, frames, fps, seed), fps);
  if (m.frames > frames) {
    m.frames = frames;
    m.poses.resize(static_cast<size_t>(frames) * m.joints * 3);
    m.trans.resize(static_cast<size_t>(frames) * 3);
    m.label.resize(frames);
  }
  return m;
}

std::vector<float> neutral_pose(const body::BodyModel& model) {
  const Joints J = find_joints(model);
  Frame f;
  f.e.assign(model.num_joints, {0.f, 0.f, 0.f});
  neutral(J, f);
  std::vector<float> pose;
  for (int j = 0; j < model.num_joints; ++j) {
    auto aa = body::rotation_to_axis_angle(euler_xyz(f.e[j][0], f.e[j][1], f.e[j][2]));
    pose.insert(pose.end(), aa.begin(), aa.end());
  }
  return pose;
}

Motion settle_lead_in(const body::BodyModel& model, const Motion& motion, int frames) {
  require(motion.frames > 0 && frames > 0, ErrorCode::kInvalidArgument, "settle_lead_in: empty motion or lead-in");
  Motion m;
  m.frames = frames;
  m.joints = motion.joints;
  m.fps = motion.fps;
  m.source = "settle";
  const std::vector<float> start = neutral_pose(model);
  auto quat = [](const float* aa) {
    const Eigen::Vector3d v(aa[0], aa[1], aa[2]);
    const double angle = v.norm();
    return angle < 1e-12 ? Eigen::Quaterniond::Identity() : Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
  };
  const float y0 = floor_offset(model);
  for (int i = 0; i < frames; ++i) {
    const float s = smoothstep(0.f, 0.7f * frames, static_cast<float>(i + 1));
    for (int j = 0; j < motion.joints; ++j) {
      const Eigen::Quaterniond q = quat(&start[j * 3]).slerp(s, quat(&motion.poses[j * 3]));
      const Eigen::AngleAxisd aa(q);
      const Eigen::Vector3d v = aa.axis() * aa.angle();
      if (s >= 1.f) {
        m.poses.insert(m.poses.end(), motion.poses.begin() + j * 3, motion.poses.begin() + j * 3 + 3);
      } else {
        m.poses.insert(m.poses.end(),
                       {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())});
      }
    }
    m.trans.push_back(motion.trans[0]);
    m.trans.push_back(y0 + s * (motion.trans[1] - y0));
    m.trans.push_back(motion.trans[2]);
    m.label.push_back("settle");
  }
  return m;
}

}  // namespace skirt::synth
