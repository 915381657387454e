// local_spacing.hpp: each point's own spacing (its kNN radius: the mean distance to its k nearest
// other points), so that splats follow the local density: small where predictions are dense, larger
// where they are sparse, instead of one radius for the whole set.
#pragma once

#include <cstddef>
#include <vector>

namespace skirt::render {

// Per-point mean distance to the k nearest other finite points (exact, host uniform grid, OpenMP).
// Non-finite points, and points with fewer than k others, get 0. Throws kInvalidArgument for a null
// array with n > 0 or k < 1.
std::vector<float> local_point_spacing(const float* xyz, size_t n, int k = 4);

}  // namespace skirt::render
