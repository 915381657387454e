// mesh_multigrid.cl: the grid transfers of the Poisson reconstruction's multigrid (lib/mesh/poisson.cpp;
// C++ references in lib/mesh/poisson_multigrid.cpp). Fields are in the relaxer's padded-row layout
// (field_smooth.cl: rows of nx + 4, voxel x at column x + 2, columns 0, 1 and nx + 2, nx + 3 copies of the
// border voxels). Grids are nested: a coarse voxel i sits on fine voxel 2 i (nf - 1 = 2 (nc - 1) per axis).

// Full-weighting restriction of the residual r = upd / keep_f (upd = keep_f * mean124 + anchor - chi, the
// change a relaxation pass would make) onto the coarse grid's relaxation anchor: anchor_c = keep_c * scale *
// R(r), R the 27-voxel (1/4, 1/2, 1/4)^3 average (renormalised where it leaves the grid). One work-item
// per padded coarse position.
__kernel void skirt_mesh_restrict(__global const float* upd, __global const float* keep_f, const int nxf,
                                  const int nyf, const int nzf, __global const float* keep_c, const int nxc,
                                  const int nyc, const int nzc, const float scale, __global float* anchor_c) {
  const int px = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  if (px >= nxc + 4 || y >= nyc || z >= nzc) return;
  const int x = clamp(px - 2, 0, nxc - 1);
  const int fx = 2 * x, fy = 2 * y, fz = 2 * z, pxf = nxf + 4;
  float acc = 0.f, wsum = 0.f;
  for (int dz = -1; dz <= 1; ++dz) {
    const int zz = fz + dz;
    if (zz < 0 || zz >= nzf) continue;
    const float wz = dz == 0 ? 0.5f : 0.25f;
    for (int dy = -1; dy <= 1; ++dy) {
      const int yy = fy + dy;
      if (yy < 0 || yy >= nyf) continue;
      const float wzy = wz * (dy == 0 ? 0.5f : 0.25f);
      const size_t row = ((size_t)zz * nyf + yy) * pxf + 2;
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = fx + dx;
        if (xx < 0 || xx >= nxf) continue;
        const float w = wzy * (dx == 0 ? 0.5f : 0.25f);
        acc += w * upd[row + xx] / keep_f[row + xx];
        wsum += w;
      }
    }
  }
  const size_t pv = ((size_t)z * nyc + y) * (nxc + 4) + px;
  anchor_c[pv] = keep_c[pv] * scale * acc / wsum;
}

// Trilinear prolongation of a coarse field onto the fine grid: chi_f = (add ? chi_f : 0) + P(e_c), over
// every padded fine position (the replicated columns get their border voxel's value). One work-item per
// padded fine position.
__kernel void skirt_mesh_prolong(__global const float* e_c, const int nxc, const int nyc, const int nzc,
                                 __global float* chi_f, const int nxf, const int nyf, const int nzf, const int add) {
  const int px = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  if (px >= nxf + 4 || y >= nyf || z >= nzf) return;
  const int x = clamp(px - 2, 0, nxf - 1);
  // Coarse voxels below and above (equal on even fine indices), each with weight 1/2 on odd ones.
  const int x0 = x >> 1, y0 = y >> 1, z0 = z >> 1;
  const int x1 = x0 + (x & 1), y1 = y0 + (y & 1), z1 = z0 + (z & 1);
  const int pxc = nxc + 4;
  __global const float* r00 = e_c + ((size_t)z0 * nyc + y0) * pxc + 2;
  __global const float* r01 = e_c + ((size_t)z0 * nyc + y1) * pxc + 2;
  __global const float* r10 = e_c + ((size_t)z1 * nyc + y0) * pxc + 2;
  __global const float* r11 = e_c + ((size_t)z1 * nyc + y1) * pxc + 2;
  const float v = 0.125f * ((r00[x0] + r00[x1]) + (r01[x0] + r01[x1]) + (r10[x0] + r10[x1]) + (r11[x0] + r11[x1]));
  const size_t pv = ((size_t)z * nyf + y) * (nxf + 4) + px;
  chi_f[pv] = add ? chi_f[pv] + v : v;
}
