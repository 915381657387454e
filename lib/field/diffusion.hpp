// diffusion.hpp: nearest-surface diffusion of a body's skinning weights onto a voxel grid (LoopReg's
// scheme, method.md §5 step 2): each voxel takes the barycentric blend of the vertex weights of the
// face holding its exact closest surface point.
#pragma once

#include <cstdint>
#include <vector>

#include "body/body_model.hpp"
#include "field/field_grid.hpp"

namespace skirt::field {

struct DiffusedField {
  GridSpec grid;
  int num_joints = 0;
  std::vector<float> weights;   // [J][nz][ny][nx], every voxel's weights sum to 1
  std::vector<float> distance;  // [nz][ny][nx], unsigned distance to the surface (metres)
  std::vector<uint8_t> inside;  // [nz][ny][nx], 1 for voxels inside the closed body (winding number > 0)
};

enum class ClosestSearch { kBvh, kBruteForce };

// Validates the body (sizes, finite vertices, non-negative weights with positive row sums) and diffuses.
// threads <= 0 uses every OpenMP thread (or 1 without OpenMP).
DiffusedField diffuse_weights(const body::BodyModel& body, const GridSpec& grid,
                              ClosestSearch search = ClosestSearch::kBvh, int threads = 0);

// Throws kInvalidSize / kInvalidValue naming the body's offending array.
void validate_body_for_field(const body::BodyModel& body);

}  // namespace skirt::field
