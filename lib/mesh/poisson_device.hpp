// poisson_device.hpp: device-side pieces of the Poisson reconstruction kept off the public header:
// the splat into a device buffer and the relaxation inputs in the smoother's padded layout.
#pragma once

#include "field/field_grid.hpp"
#include "mesh/poisson.hpp"
#include "runtime/buffer.hpp"

namespace skirt::mesh {

// [4][voxels] splat on the device (see kernels/mesh_poisson.cl).
Buffer splat_device_buffer(Runtime& rt, const field::GridSpec& g, const CellSort& s);

// anchor and keep over padded rows (nx + 4), the layout field::DeviceRelaxer takes. Enqueues only.
void poisson_rhs_device(Runtime& rt, const field::GridSpec& g, const Buffer& splat, float lap_scale, float screen,
                        Buffer& anchor_padded, Buffer& keep_padded);

}  // namespace skirt::mesh
