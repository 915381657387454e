// procedural_body.hpp: the built-in body, generated from no external data: a smooth implicit human in
// SMPL's rest T-pose (arms along +-x, y up, facing +z, pelvis joint at the origin), polygonised, with
// SMPL's 24-joint tree, smooth skinning weights, a joint regressor and a packed UV atlas.
#pragma once

#include "body/body_model.hpp"

namespace skirt::body {

struct ProceduralBodyParams {
  float height = 1.70f;        // metres, sole to crown; everything scales with it
  float girth = 1.0f;          // limb and torso thickness factor (joint positions unchanged)
  float hips = 1.0f;           // pelvis, buttock and thigh-top width factor (hip joints move out by sqrt)
  int target_vertices = 7000;  // approximate vertex count; the grid spacing is tuned to it
};

// Deterministic (bit-identical for equal params). At the default height the body spans about
// x in [-0.86, 0.86], y in [-0.935, 0.765], z in [-0.12, 0.16], inside the LBS field grid
// x, y in [-1, 1], z in [-0.4, 0.4]; heights up to about 1.80 m keep the soles above y = -1.
// num_shape and num_pose_basis are 0: shape comes from the params. Throws skirt::Error(kInvalidArgument)
// for params outside height [1.2, 2.1], girth [0.7, 1.5], hips [0.7, 1.5], target_vertices [2000, 40000].
BodyModel make_procedural_body(const ProceduralBodyParams& params = {});

}  // namespace skirt::body
