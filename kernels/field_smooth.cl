// field_smooth.cl: the LBS-field smoother (lib/field/smoother.cpp). Device fields are channel-first
// W[J][nz][ny][PX] with x fastest and each row padded by 2 replicated voxels on both sides
// (PX = nx + 4, voxel x at column x + 2), so the x taps of the replicate-padded stencil are plain
// contiguous loads. One relaxation pass:
//   T     = 5x5 in-plane box sum of W               (skirt_field_box_xy)
//   S     = sum of T over the 5 planes z-2 .. z+2     (skirt_field_relax_z; with S the 5x5x5 box sum)
//   mean  = (S - W) / 124                            (the mean of the other 124 taps)
//   W'    = keep * mean + anchor                     (keep = 1 - beta per voxel, anchor = beta * W_nn)
// then skirt_field_halo refreshes the replicated columns; skirt_field_padded_reduce measures |W' - W| on demand. mode 1
// writes the paper's Laplacian (W - mean) = (125 W - S) / 124 instead (for the energy), mode 2 the update W' - W (keep
// times the residual of the linear system, for the Poisson reconstruction's multigrid). Work-item bodies are
// straight-line code (no loops) so PoCL vectorises them across x.

// One work-item per voxel: gid = (x, y, z + nz * j). T is unpadded [J][nz][ny][nx].
__kernel void skirt_field_box_xy(__global const float* w, __global float* t, const int nx, const int ny, const int nz,
                                 const int num_joints) {
  // Local size 1 along dimension 2, so zj is uniform over a group (keeps the index math scalar).
  const int x = get_global_id(0), y = get_global_id(1), zj = get_group_id(2);
  if (x >= nx || y >= ny) return;
  const int px = nx + 4;
  __global const float* p = w + (size_t)zj * px * ny + x;
  __global const float* q0 = p + clamp(y - 2, 0, ny - 1) * px;
  __global const float* q1 = p + clamp(y - 1, 0, ny - 1) * px;
  __global const float* q2 = p + y * px;
  __global const float* q3 = p + clamp(y + 1, 0, ny - 1) * px;
  __global const float* q4 = p + clamp(y + 2, 0, ny - 1) * px;
  const float s = (q0[0] + q0[1] + q0[2] + q0[3] + q0[4]) + (q1[0] + q1[1] + q1[2] + q1[3] + q1[4]) +
                  (q2[0] + q2[1] + q2[2] + q2[3] + q2[4]) + (q3[0] + q3[1] + q3[2] + q3[3] + q3[4]) +
                  (q4[0] + q4[1] + q4[2] + q4[3] + q4[4]);
  t[((size_t)zj * ny + y) * nx + x] = s;
}

// One work-item per voxel of joint channel j: gid = (x, y, z).
__kernel void skirt_field_relax_z(__global const float* t, __global const float* w, __global float* out,
                                  __global const float* anchor, __global const float* keep, const int nx, const int ny,
                                  const int nz, const int j, const int mode) {
  const int x = get_global_id(0), y = get_global_id(1), z = get_global_id(2);
  if (x >= nx || y >= ny) return;
  const int plane = nx * ny;
  __global const float* tc = t + (size_t)j * nz * plane + y * nx + x;
  const float sum = tc[clamp(z - 2, 0, nz - 1) * plane] + tc[clamp(z - 1, 0, nz - 1) * plane] + tc[z * plane] +
                    tc[clamp(z + 1, 0, nz - 1) * plane] + tc[clamp(z + 2, 0, nz - 1) * plane];
  const int pv = (z * ny + y) * (nx + 4) + x + 2;  // padded index within a channel
  const size_t gv = (size_t)j * nz * ny * (nx + 4) + pv;
  const float wc = w[gv];
  const float mean = (sum - wc) * (1.f / 124.f);
  out[gv] = mode == 0 ? keep[pv] * mean + anchor[gv] : mode == 1 ? wc - mean : keep[pv] * mean + anchor[gv] - wc;
}

// One reduction over groups of `rows_per_item` padded rows (interior columns), one value per work-item:
// op 0 the largest |a - b| (a relaxation pass's change), op 1 the sum of (a / b)^2 (the Poisson
// multigrid's residual and right-hand-side norms, b = keep). Explicit float16 loads, because PoCL does
// not vectorise a work-item that contains a loop; op is uniform, so the branch leaves the loop.
__kernel void skirt_field_padded_reduce(__global const float* a, __global const float* b, const int nx, const int rows,
                                        const int rows_per_item, const int op, __global float* item_out) {
  const int i = get_global_id(0);
  const int r0 = i * rows_per_item;
  SKIRT_GUARD(r0, rows);
  const int r1 = min(r0 + rows_per_item, rows);
  const int nv = nx / 16;
  float16 m16 = (float16)(0.f);
  float m = 0.f;
  for (int r = r0; r < r1; ++r) {
    const size_t base = (size_t)r * (nx + 4) + 2;
    for (int k = 0; k < nv; ++k) {
      const float16 p = vload16(0, a + base + 16 * k), q = vload16(0, b + base + 16 * k);
      if (op == 0) {
        m16 = fmax(m16, fabs(p - q));
      } else {
        const float16 t = p / q;
        m16 = mad(t, t, m16);
      }
    }
    for (int x = nv * 16; x < nx; ++x) {
      const float p = a[base + x], q = b[base + x];
      m = op == 0 ? fmax(m, fabs(p - q)) : mad(p / q, p / q, m);
    }
  }
  if (op == 0) {
    const float8 h8 = fmax(m16.lo, m16.hi);
    const float4 h4 = fmax(h8.lo, h8.hi);
    const float2 h2 = fmax(h4.lo, h4.hi);
    item_out[i] = fmax(m, fmax(h2.x, h2.y));
  } else {
    const float8 h8 = m16.lo + m16.hi;
    const float4 h4 = h8.lo + h8.hi;
    const float2 h2 = h4.lo + h4.hi;
    item_out[i] = m + h2.x + h2.y;
  }
}

// Refreshes the 2 replicated columns at both ends of every padded row (rows = ny * nz * J).
__kernel void skirt_field_halo(__global float* w, const int nx, const int rows) {
  const int r = get_global_id(0);
  SKIRT_GUARD(r, rows);
  __global float* row = w + (size_t)r * (nx + 4);
  const float a = row[2], b = row[nx + 1];
  row[0] = a;
  row[1] = a;
  row[nx + 2] = b;
  row[nx + 3] = b;
}

// Projection onto the simplex as the paper parametrises it: W = clamp(W, 0, 1) / sum_j clamp(W, 0, 1),
// over every padded position (replicated columns stay copies of their border voxel).
// (A relaxation pass is a convex combination, so this only removes rounding drift.)
__kernel void skirt_field_project(__global float* w, const int npad, const int num_joints) {
  const int v = get_global_id(0);
  SKIRT_GUARD(v, npad);
  float sum = 0.f;
  for (int j = 0; j < num_joints; ++j) sum += clamp(w[(size_t)j * npad + v], 0.f, 1.f);
  const float inv = sum > 0.f ? 1.f / sum : 0.f;
  for (int j = 0; j < num_joints; ++j) {
    const size_t i = (size_t)j * npad + v;
    w[i] = sum > 0.f ? clamp(w[i], 0.f, 1.f) * inv : 1.f / (float)num_joints;
  }
}

// Per-group partial sums of the paper's energy: sum over voxels of || Lap(W)_v ||_2 over joints
// (lap in the padded layout; v counts unpadded voxels).
__kernel __attribute__((reqd_work_group_size(256, 1, 1))) void skirt_field_energy(__global const float* lap,
                                                                                  const int nx, const int nvox,
                                                                                  const int npad, const int num_joints,
                                                                                  __global float* group_sum) {
  __local float red[256];
  const int v = get_global_id(0), lid = get_local_id(0);
  float e = 0.f;
  if (v < nvox) {
    const int row = v / nx;
    const int pv = row * (nx + 4) + (v - row * nx) + 2;
    for (int j = 0; j < num_joints; ++j) {
      const float l = lap[(size_t)j * npad + pv];
      e += l * l;
    }
    e = sqrt(e);
  }
  const float total = skirt_group_sum(red, e);
  if (lid == 0) group_sum[get_group_id(0)] = total;
}
