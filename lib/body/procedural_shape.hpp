// procedural_shape.hpp: the procedural body's design: SMPL-ordered rest joints and a smooth signed
// distance field built from tapered capsules and ellipsoids hung on that skeleton.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/procedural_body.hpp"

namespace skirt::body {

constexpr int kProceduralJoints = 24;

struct Vec3f {
  float x = 0, y = 0, z = 0;
};

// One primitive of the field; it is blended into its group with smooth-min width k.
struct ShapePrimitive {
  enum Kind { kCapsule, kEllipsoid } kind = kCapsule;
  Vec3f a, b;            // capsule: the two ends; ellipsoid: a = centre, b = semi-axes
  float ra = 0, rb = 0;  // capsule radii at a and b
  float k = 0;           // smooth-min blend width
};

// A body part for skinning: the segment a-b moves with joint `joint`.
struct ShapeBone {
  int joint = 0;
  Vec3f a, b;
};

struct ProceduralShape {
  float scale = 1;                               // height / design height
  std::array<Vec3f, kProceduralJoints> joints;   // rest joints, SMPL order
  std::array<int, kProceduralJoints> parents{};  // SMPL kintree
  std::array<std::string, kProceduralJoints> names;
  std::vector<ShapePrimitive> torso, left_leg, right_leg;  // torso also holds head and arms
  float leg_blend = 0;                                     // smooth-min width joining each leg to the torso
  std::vector<ShapeBone> bones;
  Vec3f lo, hi;  // bounding box of the surface (primitive extents)

  // Signed distance estimate (negative inside). The legs are joined to the torso separately and then
  // united with a hard min, so they never blend into each other.
  float sdf(float x, float y, float z) const;

  // Height of the crotch: the highest y below the pelvis where the mid-plane x = 0 leaves the body.
  float crotch_height() const;
};

ProceduralShape make_procedural_shape(const ProceduralBodyParams& params);

}  // namespace skirt::body
