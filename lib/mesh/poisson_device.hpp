// poisson_device.hpp: device-side pieces of the Poisson reconstruction kept off the public header:
// the splat into a device buffer, the relaxation inputs in the smoother's padded layout and the
// multigrid's transfers (kernels/mesh_multigrid.cl; references in poisson.hpp).
#pragma once

#include "field/field_grid.hpp"
#include "mesh/poisson.hpp"
#include "runtime/buffer.hpp"

namespace skirt::mesh {

// [4][voxels] splat on the device (see kernels/mesh_poisson.cl).
Buffer splat_device_buffer(Runtime& rt, const field::GridSpec& g, const SplatEntries& e);

// anchor and keep over padded rows (nx + 4), the layout field::DeviceRelaxer takes. Enqueues only.
void poisson_rhs_device(Runtime& rt, const field::GridSpec& g, const Buffer& splat, float lap_scale, float screen,
                        Buffer& anchor_padded, Buffer& keep_padded);

// Padded layouts throughout; enqueue only (sum_squares_device reads its partial sums back).
// anchor_c = keep_c * scale * R(upd / keep_f), the full-weighting restriction of the residual.
void restrict_residual_device(Runtime& rt, const field::GridSpec& fine, const Buffer& upd, const Buffer& keep_f,
                              const field::GridSpec& coarse, const Buffer& keep_c, float scale, Buffer& anchor_c);
// chi_f = (add ? chi_f : 0) + P(e_c), trilinear, every padded column written.
void prolong_device(Runtime& rt, const field::GridSpec& coarse, const Buffer& e_c, const field::GridSpec& fine,
                    Buffer& chi_f, bool add);
// Sum over the grid's voxels of (a / keep)^2.
double sum_squares_device(Runtime& rt, const field::GridSpec& g, const Buffer& a, const Buffer& keep);

}  // namespace skirt::mesh
