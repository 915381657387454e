// point_spacing.hpp: a robust estimate of a point set's typical nearest-neighbour distance, which
// sets the renderer's splat radius. A spatial sample of about 2000 points (chosen by a hash of their
// coordinates, so the estimate does not depend on the order of the points) is searched exactly
// against all points on a host uniform grid; the result is the mean of the central 80% of those
// distances, so outliers, clumps and exact duplicates (ignored as neighbours) barely move it.
#pragma once

#include <cstddef>

namespace skirt::render {

// Estimated nearest-neighbour spacing of n points (xyz interleaved; non-finite points ignored).
// Returns 0 when there are fewer than two distinct finite points. Throws kInvalidArgument for a null
// array with n > 0. `sample` is the target sample size (all points are used when n <= 2 * sample).
float estimate_point_spacing(const float* xyz, size_t n, size_t sample = 2000);

}  // namespace skirt::render
