// field_query.hpp: trilinear lookups of a channel-first field [J][nz][ny][nx] at points in physical
// coordinates, on the host and on the device. Layouts: points P[3][n_pad] (row 0 = x, 1 = y, 2 = z),
// output W[J][n_pad], both channel-first so they feed L_LBS directly; entries from n to n_pad are untouched.
// Coordinates clamp to the grid border (non-finite ones go to the lower border); the non-negative
// trilinear weights are renormalised to sum to 1 (uniform 1/J if all vanish).
#pragma once

#include <vector>

#include "field/field_grid.hpp"
#include "runtime/cl.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::field {

// Host: field has J * grid.voxels() floats; points 3 * n_pad; out J * n_pad (resized if smaller).
void query_field_host(const GridSpec& grid, int num_joints, const float* field, const float* points, int n, int n_pad,
                      float* out);

// Device: the same with buffers (field J * voxels, points 3 * n_pad, out J * n_pad floats). Enqueues only.
void query_field_device(Runtime& rt, const GridSpec& grid, int num_joints, cl_mem field, cl_mem points, int n,
                        int n_pad, cl_mem out);

// Samples a field at every voxel centre of another grid (the smoother's prolongation / restriction).
std::vector<float> resample_field_host(const GridSpec& src, int num_joints, const std::vector<float>& field,
                                       const GridSpec& dst);

}  // namespace skirt::field
