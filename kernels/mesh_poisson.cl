// mesh_poisson.cl: the grid inputs of the screened Poisson reconstruction (lib/mesh/poisson.cpp); the
// solve itself is the field smoother's relaxation (field_smooth.cl) on one channel.
// Grids are x fastest, voxel centres at lo + i * sp per axis; a cell (i, j, k) spans voxels i..i+1.

// Scatters the splat's non-zero voxels (summed on the host, unique indices: no two work-items write one
// voxel) into out [4][nvox], zeroed before: the vector field's x, y, z channels and the weight sum.
__kernel void skirt_mesh_splat_scatter(__global const uint* voxel, __global const float* value, const int count,
                                       const uint nvox, __global float* out) {
  const int i = get_global_id(0);
  SKIRT_GUARD(i, count);
  const size_t v = voxel[i];
  out[v] = value[4 * i];
  out[nvox + v] = value[4 * i + 1];
  out[2 * (size_t)nvox + v] = value[4 * i + 2];
  out[3 * (size_t)nvox + v] = value[4 * i + 3];
}

// The relaxation's inputs for  lap(chi) = div(V) + a * chi  (the screened equation) in the smoother's
// form chi' = keep * mean124(chi) + anchor, over the padded layout (rows of nx + 4, column px holds voxel
// clamp(px - 2, 0, nx - 1)). With lap ~ (mean124 - chi) / (1.008 h^2):
//   keep = 1 / (1 + screen * D),  anchor = -keep * 1.008 h^2 * vscale * div(sum w n),
// D the weight sum, div by central differences (one-sided at the grid's faces).
__kernel void skirt_mesh_rhs(__global const float* splat, const int nx, const int ny, const int nz, const float isx,
                             const float isy, const float isz, const float lap_scale, const float screen,
                             __global float* anchor, __global float* keep) {
  const int px = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  if (px >= nx + 4 || y >= ny || z >= nz) return;
  const int x = clamp(px - 2, 0, nx - 1);
  const size_t nvox = (size_t)nx * ny * nz;
  __global const float* vx = splat;
  __global const float* vy = splat + nvox;
  __global const float* vz = splat + 2 * nvox;
  const int x0 = max(x - 1, 0), x1 = min(x + 1, nx - 1);
  const int y0 = max(y - 1, 0), y1 = min(y + 1, ny - 1);
  const int z0 = max(z - 1, 0), z1 = min(z + 1, nz - 1);
  const size_t row = ((size_t)z * ny + y) * nx;
  const float div = (vx[row + x1] - vx[row + x0]) * isx / (float)(x1 - x0) +
                    (vy[((size_t)z * ny + y1) * nx + x] - vy[((size_t)z * ny + y0) * nx + x]) * isy / (float)(y1 - y0) +
                    (vz[((size_t)z1 * ny + y) * nx + x] - vz[((size_t)z0 * ny + y) * nx + x]) * isz / (float)(z1 - z0);
  const float k = 1.f / (1.f + screen * splat[3 * nvox + row + x]);
  const size_t pv = ((size_t)z * ny + y) * (nx + 4) + px;
  keep[pv] = k;
  anchor[pv] = -k * lap_scale * div;
}
