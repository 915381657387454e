// procedural_shape.cpp: the design numbers (metres, for a 1.70 m body with girth = hips = 1) and the
// field evaluation. The left side (+x) is designed; the right side is its mirror image.
#include "body/procedural_shape.hpp"

#include <algorithm>
#include <cmath>

namespace skirt::body {
namespace {

constexpr float kDesignCrown = 0.765f;  // head ellipsoid top
constexpr float kDesignSole = -0.935f;  // foot ellipsoid bottom

Vec3f mirror(Vec3f p) { return {-p.x, p.y, p.z}; }
Vec3f scaled(Vec3f p, float s) { return {p.x * s, p.y * s, p.z * s}; }

ShapePrimitive capsule(Vec3f a, float ra, Vec3f b, float rb, float k) {
  ShapePrimitive p;
  p.kind = ShapePrimitive::kCapsule;
  p.a = a, p.b = b, p.ra = ra, p.rb = rb, p.k = k;
  return p;
}

ShapePrimitive ellipsoid(Vec3f c, Vec3f r, float k) {
  ShapePrimitive p;
  p.kind = ShapePrimitive::kEllipsoid;
  p.a = c, p.b = r, p.k = k;
  return p;
}

ShapePrimitive mirrored(ShapePrimitive p) {
  p.a = mirror(p.a);
  if (p.kind == ShapePrimitive::kCapsule) p.b = mirror(p.b);
  return p;
}

ShapePrimitive scaled(ShapePrimitive p, float s) {
  p.a = scaled(p.a, s), p.b = scaled(p.b, s);
  p.ra *= s, p.rb *= s, p.k *= s;
  return p;
}

// Tapered capsule: distance to the segment minus the radius interpolated at the closest point.
float capsule_sdf(const ShapePrimitive& p, float x, float y, float z) {
  const float bx = p.b.x - p.a.x, by = p.b.y - p.a.y, bz = p.b.z - p.a.z;
  const float px = x - p.a.x, py = y - p.a.y, pz = z - p.a.z;
  float t = (px * bx + py * by + pz * bz) / (bx * bx + by * by + bz * bz);
  t = std::min(1.f, std::max(0.f, t));
  const float dx = px - t * bx, dy = py - t * by, dz = pz - t * bz;
  return std::sqrt(dx * dx + dy * dy + dz * dz) - (p.ra + t * (p.rb - p.ra));
}

// Ellipsoid distance estimate k0 (k0 - 1) / k1 (exact on the surface, smooth, a bound elsewhere).
float ellipsoid_sdf(const ShapePrimitive& p, float x, float y, float z) {
  const float qx = (x - p.a.x) / p.b.x, qy = (y - p.a.y) / p.b.y, qz = (z - p.a.z) / p.b.z;
  const float k0 = std::sqrt(qx * qx + qy * qy + qz * qz);
  const float rx = qx / p.b.x, ry = qy / p.b.y, rz = qz / p.b.z;
  const float k1 = std::sqrt(rx * rx + ry * ry + rz * rz);
  if (k1 < 1e-12f) return -std::min(p.b.x, std::min(p.b.y, p.b.z));
  return k0 * (k0 - 1.f) / k1;
}

float primitive_sdf(const ShapePrimitive& p, float x, float y, float z) {
  return p.kind == ShapePrimitive::kCapsule ? capsule_sdf(p, x, y, z) : ellipsoid_sdf(p, x, y, z);
}

// Polynomial smooth minimum of width k.
float smin(float a, float b, float k) {
  const float h = std::max(k - std::fabs(a - b), 0.f) / k;
  return std::min(a, b) - h * h * k * 0.25f;
}

float group_sdf(const std::vector<ShapePrimitive>& g, float x, float y, float z) {
  float d = primitive_sdf(g[0], x, y, z);
  for (size_t i = 1; i < g.size(); ++i) d = smin(d, primitive_sdf(g[i], x, y, z), g[i].k);
  return d;
}

void grow_box(Vec3f& lo, Vec3f& hi, const ShapePrimitive& p) {
  auto add = [&](Vec3f c, float rx, float ry, float rz) {
    lo = {std::min(lo.x, c.x - rx), std::min(lo.y, c.y - ry), std::min(lo.z, c.z - rz)};
    hi = {std::max(hi.x, c.x + rx), std::max(hi.y, c.y + ry), std::max(hi.z, c.z + rz)};
  };
  if (p.kind == ShapePrimitive::kEllipsoid) {
    add(p.a, p.b.x, p.b.y, p.b.z);
  } else {
    add(p.a, p.ra, p.ra, p.ra);
    add(p.b, p.rb, p.rb, p.rb);
  }
}

}  // namespace

float ProceduralShape::sdf(float x, float y, float z) const {
  const float t = group_sdf(torso, x, y, z);
  const float l = smin(t, group_sdf(left_leg, x, y, z), leg_blend);
  const float r = smin(t, group_sdf(right_leg, x, y, z), leg_blend);
  return std::min(l, r);
}

float ProceduralShape::crotch_height() const {
  // March down the mid-plane in 1 mm steps; at each height scan z across the body's depth.
  const float step = 0.001f * scale;
  for (float y = joints[0].y; y > lo.y; y -= step) {
    bool inside = false;
    for (float z = lo.z; z <= hi.z && !inside; z += 2 * step) inside = sdf(0.f, y, z) < 0;
    if (!inside) return y;
  }
  return lo.y;
}

ProceduralShape make_procedural_shape(const ProceduralBodyParams& params) {
  ProceduralShape s;
  const float sc = params.height / (kDesignCrown - kDesignSole);
  const float g = params.girth, hp = params.hips;
  s.scale = sc;
  s.names = {"pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
             "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
             "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
             "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};
  s.parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
  // Left-side and centre joints; odd/even pairs are mirrored below.
  Vec3f j[kProceduralJoints];
  j[0] = {0.f, 0.f, 0.f};
  j[1] = {0.07f * std::sqrt(hp), -0.085f, -0.005f};
  j[3] = {0.f, 0.105f, -0.02f};
  j[4] = {0.095f, -0.475f, 0.005f};
  j[6] = {0.f, 0.235f, -0.01f};
  j[7] = {0.085f, -0.86f, -0.035f};
  j[9] = {0.f, 0.29f, 0.f};
  j[10] = {0.11f, -0.915f, 0.085f};
  j[12] = {0.f, 0.505f, -0.025f};
  j[13] = {0.075f, 0.42f, -0.01f};
  j[15] = {0.f, 0.58f, 0.015f};
  j[16] = {0.175f, 0.445f, -0.02f};
  j[18] = {0.44f, 0.435f, -0.035f};
  j[20] = {0.685f, 0.44f, -0.03f};
  j[22] = {0.77f, 0.437f, -0.03f};
  for (int left : {1, 4, 7, 10, 13, 16, 18, 20, 22}) j[left + 1] = mirror(j[left]);
  for (int i = 0; i < kProceduralJoints; ++i) s.joints[i] = scaled(j[i], sc);

  // Torso, neck, head (centre line).
  std::vector<ShapePrimitive> t;
  t.push_back(ellipsoid({0.f, -0.03f, -0.01f}, {0.15f * hp * g, 0.115f, 0.105f * g}, 0));
  t.push_back(ellipsoid({0.065f * hp, -0.07f, -0.045f}, {0.08f * hp, 0.09f, 0.075f * g}, 0.04f));
  t.push_back(mirrored(t.back()));
  t.push_back(ellipsoid({0.f, 0.12f, 0.f}, {0.135f * g, 0.14f, 0.1f * g}, 0.08f));
  t.push_back(ellipsoid({0.f, 0.31f, -0.005f}, {0.165f * g, 0.15f, 0.11f * g}, 0.08f));
  t.push_back(capsule({0.f, 0.45f, -0.03f}, 0.06f * g, {0.17f, 0.44f, -0.025f}, 0.052f * g, 0.05f));
  t.push_back(mirrored(t.back()));
  t.push_back(capsule({0.f, 0.44f, -0.025f}, 0.06f * g, {0.f, 0.6f, -0.005f}, 0.05f * g, 0.04f));
  t.push_back(ellipsoid({0.f, 0.665f, 0.015f}, {0.077f, 0.1f, 0.095f}, 0.04f));
  t.push_back(ellipsoid({0.f, 0.615f, 0.045f}, {0.055f, 0.05f, 0.06f}, 0.03f));
  t.push_back(ellipsoid({0.f, 0.655f, 0.1f}, {0.014f, 0.024f, 0.022f}, 0.015f));  // nose
  // Arms and hands (T-pose, palms down), left then mirrored.
  std::vector<ShapePrimitive> arm;
  arm.push_back(ellipsoid({0.19f, 0.45f, -0.02f}, {0.07f * g, 0.06f * g, 0.06f * g}, 0.04f));
  arm.push_back(capsule(j[16], 0.05f * g, j[18], 0.038f * g, 0.04f));
  arm.push_back(capsule(j[18], 0.038f * g, j[20], 0.028f * g, 0.02f));
  arm.push_back(ellipsoid({0.775f, 0.437f, -0.03f}, {0.095f, 0.024f, 0.048f}, 0.02f));
  arm.push_back(capsule({0.72f, 0.43f, 0.005f}, 0.02f, {0.775f, 0.425f, 0.045f}, 0.017f, 0.015f));
  for (const auto& p : arm) t.push_back(p);
  for (const auto& p : arm) t.push_back(mirrored(p));
  // Legs: thigh, calf, shin, foot, heel.
  std::vector<ShapePrimitive> leg;
  // Thigh tops keep a gap at the mid-plane: heavier legs stand further apart rather than fuse.
  const float thigh_r = 0.082f * g * std::sqrt(hp), thigh_x = std::max(0.095f * hp, thigh_r + 0.013f);
  leg.push_back(capsule({thigh_x, -0.09f, 0.f}, thigh_r, j[4], 0.05f * g, 0));
  leg.push_back(ellipsoid({0.093f, -0.61f, -0.025f}, {0.05f * g, 0.12f, 0.052f * g}, 0.05f));
  leg.push_back(capsule(j[4], 0.05f * g, j[7], 0.033f * g, 0.03f));
  leg.push_back(ellipsoid({0.1f, -0.905f, 0.035f}, {0.045f, 0.03f, 0.125f}, 0.03f));
  leg.push_back(ellipsoid({0.085f, -0.9f, -0.055f}, {0.035f, 0.035f, 0.04f}, 0.02f));
  s.lo = {1e9f, 1e9f, 1e9f};
  s.hi = {-1e9f, -1e9f, -1e9f};
  for (auto& p : t) {
    s.torso.push_back(scaled(p, sc));
    grow_box(s.lo, s.hi, s.torso.back());
  }
  for (auto& p : leg) {
    s.left_leg.push_back(scaled(p, sc));
    s.right_leg.push_back(scaled(mirrored(p), sc));
    grow_box(s.lo, s.hi, s.left_leg.back());
    grow_box(s.lo, s.hi, s.right_leg.back());
  }
  s.leg_blend = 0.05f * sc;

  // Bones: each joint owns the segments to its children; leaves end at the crown, fingertip, toe tip.
  auto bone = [&](int joint, Vec3f a, Vec3f b) { s.bones.push_back({joint, scaled(a, sc), scaled(b, sc)}); };
  for (int c = 1; c < kProceduralJoints; ++c) bone(s.parents[c], j[s.parents[c]], j[c]);
  bone(15, j[15], {0.f, 0.74f, 0.015f});
  bone(22, j[22], {0.86f, 0.437f, -0.03f});
  bone(23, j[23], mirror({0.86f, 0.437f, -0.03f}));
  bone(10, j[10], {0.11f, -0.915f, 0.14f});
  bone(11, j[11], mirror({0.11f, -0.915f, 0.14f}));
  return s;
}

}  // namespace skirt::body
