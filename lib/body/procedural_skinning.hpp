// procedural_skinning.hpp: skinning weights and a joint regressor for the procedural body.
#pragma once

#include <vector>

#include "body/mesh_marching_cubes.hpp"
#include "body/procedural_shape.hpp"

namespace skirt::body {

// V*24 weights: a softmax over distances to each joint's bones, diffused over the mesh, pruned below 3 %,
// rows summing to 1. Joints of one leg never reach vertices on the other side of the mid-plane.
std::vector<float> procedural_skinning_weights(const ProceduralShape& shape, const TriMesh& mesh);

// J*V regressor: each joint is a convex combination of the vertices in a shell around it (smooth
// falloff weights reshaped as maximum-entropy coordinates so the combination lands exactly on the joint;
// a minimal affine correction, possibly slightly negative, if the joint were outside the shell's hull).
// rest_joints receives regressor * vertices (J*3).
std::vector<float> procedural_joint_regressor(const ProceduralShape& shape, const TriMesh& mesh,
                                              std::vector<float>& rest_joints);

}  // namespace skirt::body
