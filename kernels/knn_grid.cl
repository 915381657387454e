// knn_grid.cl: exact nearest neighbours on a uniform grid built on device, batched over frames.
// Build: per-frame bounding box (two passes) -> grid parameters -> counting sort of points by cell
// (count, two-pass exclusive scan, scatter, per-cell ordering by index) into SoA rows.
// Query: rings of cells around the query's cell, grown until the K-th best distance is below the
// distance to every unvisited cell (so the result is exact); rows of cells whose box is farther than
// the current K-th best are skipped.
// Point fields use strides: element (frame f, channel c, point i) lives at f*fs + c*cs + i.
// Grid parameters per frame, 8 floats: origin x,y,z, cell size h, 1/h, nx, ny, nz.
// Border cells are treated as unbounded outwards, so points outside the box (rounding) stay exact.

#ifndef KNN_K
#define KNN_K 1
#endif
#ifndef KNN_WG
#define KNN_WG 128
#endif
#define KNN_INF 3.0e38f

// Pass 1 of the bounding box: per work-group min/max of one frame -> partial[(f*groups + g)*6 + 0..5].
__kernel void skirt_knn_bbox_partial(__global const float* xyz, const uint fs, const uint cs,
                                     __global const int* counts, __global float* partial,
                                     __local float* scratch /* 6*KNN_WG */) {
  const uint i = get_global_id(0), f = get_global_id(1), lid = get_local_id(0);
  const uint groups = get_num_groups(0);
  const bool valid = i < (uint)counts[f];
  for (int c = 0; c < 3; ++c) {
    const float v = valid ? xyz[f * fs + c * cs + i] : 0.f;
    scratch[c * KNN_WG + lid] = valid ? v : KNN_INF;         // min lanes
    scratch[(3 + c) * KNN_WG + lid] = valid ? v : -KNN_INF;  // max lanes
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint o = KNN_WG / 2; o > 0; o >>= 1) {
    if (lid < o) {
      for (int c = 0; c < 3; ++c) {
        scratch[c * KNN_WG + lid] = fmin(scratch[c * KNN_WG + lid], scratch[c * KNN_WG + lid + o]);
        scratch[(3 + c) * KNN_WG + lid] = fmax(scratch[(3 + c) * KNN_WG + lid], scratch[(3 + c) * KNN_WG + lid + o]);
      }
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0)
    for (int k = 0; k < 6; ++k) partial[(f * groups + get_group_id(0)) * 6 + k] = scratch[k * KNN_WG];
}

// Pass 2: one work-group per frame reduces the partial boxes and picks the grid: about
// cells_per_point * count cells over the box, axes much thinner than a cell get one cell, at most ccap cells.
__kernel void skirt_knn_grid_params(__global const float* partial, const uint groups, __global const int* counts,
                                    const uint ccap, const float cells_per_point, __global float* params,
                                    __local float* scratch /* 6*KNN_WG */) {
  const uint lid = get_local_id(0), f = get_group_id(1);
  float acc[6] = {KNN_INF, KNN_INF, KNN_INF, -KNN_INF, -KNN_INF, -KNN_INF};
  for (uint g = lid; g < groups; g += KNN_WG)
    for (int k = 0; k < 6; ++k) {
      const float v = partial[(f * groups + g) * 6 + k];
      acc[k] = k < 3 ? fmin(acc[k], v) : fmax(acc[k], v);
    }
  for (int k = 0; k < 6; ++k) scratch[k * KNN_WG + lid] = acc[k];
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint o = KNN_WG / 2; o > 0; o >>= 1) {
    if (lid < o)
      for (int k = 0; k < 6; ++k) {
        const float a = scratch[k * KNN_WG + lid], b = scratch[k * KNN_WG + lid + o];
        scratch[k * KNN_WG + lid] = k < 3 ? fmin(a, b) : fmax(a, b);
      }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid != 0) return;
  float lo[3], ext[3], maxe = 0.f;
  for (int c = 0; c < 3; ++c) {
    lo[c] = scratch[c * KNN_WG];
    ext[c] = scratch[(3 + c) * KNN_WG] - lo[c];
    maxe = fmax(maxe, ext[c]);
  }
  const float target = clamp(cells_per_point * (float)counts[f], 1.f, (float)ccap);
  float h = 1.f;
  int n[3] = {1, 1, 1};
  const bool finite_box = isfinite(lo[0]) && isfinite(lo[1]) && isfinite(lo[2]) && isfinite(maxe);
  if (finite_box && maxe > 0.f) {
    // Drop axes thinner than the cell size and re-solve over the rest (planes, lines).
    // int, not bool: Mesa 22.3's Rusticl crashes in its NIR passes on a private bool array.
    int active[3] = {1, 1, 1};
    for (int it = 0; it < 3; ++it) {
      float prod = 1.f;
      int k = 0;
      for (int c = 0; c < 3; ++c)
        if (active[c]) {
          prod *= ext[c];
          ++k;
        }
      if (k == 0) break;  // every axis is thinner than a cell: keep the last size
      h = pow(prod / target, 1.f / (float)k);
      bool changed = false;
      for (int c = 0; c < 3; ++c)
        if (active[c] && ext[c] <= h) {
          active[c] = 0;
          changed = true;
        }
      if (!changed) break;
    }
    h = fmax(h, maxe * 1e-6f);  // a floor so 1/h stays finite
    // ceil() can overshoot the capacity: grow h until the product fits.
    for (int it = 0; it < 200; ++it) {
      float prod = 1.f;
      for (int c = 0; c < 3; ++c) {
        n[c] = (int)clamp(ceil(ext[c] / h), 1.f, 1048576.f);
        prod *= (float)n[c];
      }
      if (prod <= (float)ccap) break;
      h *= 1.05f;
    }
    // Never index past the cell capacity: fall back to a single cell.
    if ((float)n[0] * (float)n[1] * (float)n[2] > (float)ccap) {
      h = maxe;
      n[0] = n[1] = n[2] = 1;
    }
  } else {
    for (int c = 0; c < 3; ++c) lo[c] = isfinite(lo[c]) ? lo[c] : 0.f;
  }
  __global float* p = params + f * 8;
  p[0] = lo[0];
  p[1] = lo[1];
  p[2] = lo[2];
  p[3] = h;
  p[4] = 1.f / h;
  p[5] = (float)n[0];
  p[6] = (float)n[1];
  p[7] = (float)n[2];
}

// Cell coordinate of value v on an axis of n cells (NaN maps to 0, far values clamp to the border).
inline int knn_cell_axis(float v, float o, float inv_h, int n) {
  const float t = (v - o) * inv_h;
  return t >= 0.f ? min((int)fmin(t, 16777216.f), n - 1) : 0;
}

// Counting sort, step 1: each point's cell, and a histogram per frame (cell_count is [frames][ccap], zeroed).
__kernel void skirt_knn_cell_count(__global const float* xyz, const uint fs, const uint cs, __global const int* counts,
                                   const uint pad, __global const float* params, const uint ccap, __global int* cell_of,
                                   volatile __global int* cell_count) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= (uint)counts[f]) return;
  __global const float* p = params + f * 8;
  const int nx = (int)p[5], ny = (int)p[6], nz = (int)p[7];
  const int cx = knn_cell_axis(xyz[f * fs + i], p[0], p[4], nx);
  const int cy = knn_cell_axis(xyz[f * fs + cs + i], p[1], p[4], ny);
  const int cz = knn_cell_axis(xyz[f * fs + 2 * cs + i], p[2], p[4], nz);
  const int cell = (cz * ny + cy) * nx + cx;
  cell_of[f * pad + i] = cell;
  atomic_inc(&cell_count[f * ccap + cell]);
}

// Step 2a: sums of KNN_CHUNK consecutive cells -> block_sum[f*nblocks + b].
#ifndef KNN_CHUNK
#define KNN_CHUNK 256
#endif
__kernel void skirt_knn_scan_blocks(__global const int* cell_count, const uint ccap, const uint nblocks,
                                    __global int* block_sum) {
  const uint b = get_global_id(0), f = get_global_id(1);
  if (b >= nblocks) return;
  const uint c0 = b * KNN_CHUNK, c1 = min(c0 + KNN_CHUNK, ccap);
  int s = 0;
  for (uint c = c0; c < c1; ++c) s += cell_count[f * ccap + c];
  block_sum[f * nblocks + b] = s;
}

// Step 2b: exclusive scan inside each block plus the sum of the blocks before it. Writes cell_start
// ([frames][ccap+1], last entry = count) and turns cell_count into the scatter cursor.
__kernel void skirt_knn_scan_apply(__global int* cell_count, const uint ccap, const uint nblocks,
                                   __global const int* block_sum, __global int* cell_start) {
  const uint b = get_global_id(0), f = get_global_id(1);
  if (b >= nblocks) return;
  int run = 0;
  for (uint k = 0; k < b; ++k) run += block_sum[f * nblocks + k];
  const uint c0 = b * KNN_CHUNK, c1 = min(c0 + KNN_CHUNK, ccap);
  for (uint c = c0; c < c1; ++c) {
    const int n = cell_count[f * ccap + c];
    cell_start[f * (ccap + 1) + c] = run;
    cell_count[f * ccap + c] = run;
    run += n;
  }
  if (b == nblocks - 1) cell_start[f * (ccap + 1) + ccap] = run;
}

// Step 3: scatter point indices into cell order (slot order within a cell is arbitrary here).
__kernel void skirt_knn_scatter(__global const int* counts, const uint pad, __global const int* cell_of,
                                volatile __global int* cursor, const uint ccap, __global int* sorted_id) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= (uint)counts[f]) return;
  const int slot = atomic_inc(&cursor[f * ccap + cell_of[f * pad + i]]);
  sorted_id[f * pad + slot] = (int)i;
}

// Step 4: per cell, sort the indices ascending (insertion sort: cells hold a few points) so the order,
// and with it every tie-break, is deterministic; then gather the coordinates as SoA rows
// sorted_xyz[f*3*spad + c*spad + slot] (spad >= pad + 8: the K = 1 scan reads 8 at a time).
__kernel void skirt_knn_cell_sort(__global const float* xyz, const uint fs, const uint cs, const uint pad,
                                  __global const float* params, __global const int* cell_start, const uint ccap,
                                  __global int* sorted_id, __global float* sorted_xyz, const uint spad) {
  const uint cell = get_global_id(0), f = get_global_id(1);
  __global const float* p = params + f * 8;
  if (cell >= (uint)((int)p[5] * (int)p[6] * (int)p[7])) return;
  const int s = cell_start[f * (ccap + 1) + cell], e = cell_start[f * (ccap + 1) + cell + 1];
  __global int* ids = sorted_id + f * pad;
  for (int k = s + 1; k < e; ++k) {
    const int v = ids[k];
    int j = k - 1;
    while (j >= s && ids[j] > v) {
      ids[j + 1] = ids[j];
      --j;
    }
    ids[j + 1] = v;
  }
  __global float* out = sorted_xyz + f * 3 * spad;
  for (int k = s; k < e; ++k) {
    const int i = ids[k];
    out[k] = xyz[f * fs + i];
    out[spad + k] = xyz[f * fs + cs + i];
    out[2 * spad + k] = xyz[f * fs + 2 * cs + i];
  }
}

// Distance from v to the cell interval [k, k1] of an axis, border cells unbounded outwards.
inline float knn_slab(float v, float o, float h, int k, int k1, int n) {
  const float lo = k > 0 ? o + (float)k * h : -KNN_INF;
  const float hi = k1 < n - 1 ? o + (float)(k1 + 1) * h : KNN_INF;
  return fmax(0.f, fmax(lo - v, v - hi));
}

#if KNN_K > 1
// Inserts d into the ascending vector b (lanes 0..7; only lanes < KNN_K matter), branch-free:
// lanes with b <= d keep their value, the next lane takes d, later lanes shift up by one.
inline float8 knn_insert8(float8 b, float d) {
  const int8 keep = b <= (float8)(d);
  const int8 here = (int8)(-1, keep.s0, keep.s1, keep.s2, keep.s3, keep.s4, keep.s5, keep.s6);
  const float8 shifted = (float8)(b.s0, b.s0, b.s1, b.s2, b.s3, b.s4, b.s5, b.s6);
  return select(select(shifted, (float8)(d), here), b, keep);
}
#endif

// The exact K nearest points of one frame's grid to q. Returns the ascending squared distances in
// lanes 0..K-1 (INF when the frame has fewer points); for K = 1 also the sorted slot of the nearest
// (-1 if none). Sorted slots order points by (cell, index), so ties resolve deterministically.
// Candidates are scanned 8 at a time from SoA rows (per-lane best for K = 1, a sorted vector for K > 1).
inline float8 knn_search(float3 q, __global const float* p, __global const int* start, __global const float* sx,
                         const uint spad, int* slot_out) {
  __global const float* sy = sx + spad;
  __global const float* sz = sx + 2 * spad;
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
#if KNN_K == 1
  float8 b8 = (float8)(KNN_INF);
  int8 p8 = (int8)(-1);
#else
  float8 best = (float8)(KNN_INF);
  const int8 in_k = lane < (int8)(KNN_K);
#endif
  float worst = KNN_INF;
  const float ox = p[0], oy = p[1], oz = p[2], h = p[3], inv_h = p[4];
  const int nx = (int)p[5], ny = (int)p[6], nz = (int)p[7];
  const int cx = knn_cell_axis(q.x, ox, inv_h, nx), cy = knn_cell_axis(q.y, oy, inv_h, ny),
            cz = knn_cell_axis(q.z, oz, inv_h, nz);
  // Slack for the rounding between cell assignment and face positions.
  const float eps = 1e-4f * h + 1e-6f * (fabs(ox) + fabs(oy) + fabs(oz) + (float)(nx + ny + nz) * h);
  for (int r = 0;; ++r) {
    const int z0 = max(cz - r, 0), z1 = min(cz + r, nz - 1), y0 = max(cy - r, 0), y1 = min(cy + r, ny - 1);
    for (int z = z0; z <= z1; ++z) {
      const float tz = knn_slab(q.z, oz, h, z, z, nz) - eps;
      const float dz2 = tz > 0.f ? tz * tz : 0.f;
      if (dz2 > worst) continue;
      for (int y = y0; y <= y1; ++y) {
        const float ty = knn_slab(q.y, oy, h, y, y, ny) - eps;
        const float dyz2 = dz2 + (ty > 0.f ? ty * ty : 0.f);
        if (dyz2 > worst) continue;
        const bool full = (abs(z - cz) == r) || (abs(y - cy) == r);
        // A full row of the ring, or only its two end cells; consecutive x cells are contiguous in memory.
        for (int seg = 0; seg < (full ? 1 : 2); ++seg) {
          int xa, xb;
          if (full) {
            xa = max(cx - r, 0);
            xb = min(cx + r, nx - 1);
          } else {
            xa = xb = seg == 0 ? cx - r : cx + r;
            if (xa < 0 || xa >= nx) continue;
          }
          const float tx = knn_slab(q.x, ox, h, xa, xb, nx) - eps;
          if (dyz2 + (tx > 0.f ? tx * tx : 0.f) > worst) continue;
          const int row = (z * ny + y) * nx;
          const int s = start[row + xa], e = start[row + xb + 1];
          int k = s;
#if KNN_K == 1
          // Rows are padded by 8, so the last partial group of a segment is loaded whole and masked.
          for (; k < e; k += 8) {
            const float8 dx = vload8(0, sx + k) - q.x, dy = vload8(0, sy + k) - q.y, dz = vload8(0, sz + k) - q.z;
            const float8 d = dx * dx + dy * dy + dz * dz;
            const int8 slot = lane + k;
            const int8 better = isless(d, b8) & (slot < (int8)(e));
            b8 = select(b8, d, better);
            p8 = select(p8, slot, better);
          }
          const float4 m4 = fmin(b8.lo, b8.hi);
          const float2 m2 = fmin(m4.lo, m4.hi);
          worst = fmin(m2.x, m2.y);
#else
          for (; k < e; k += 8) {
            const float8 dx = vload8(0, sx + k) - q.x, dy = vload8(0, sy + k) - q.y, dz = vload8(0, sz + k) - q.z;
            const float8 d = dx * dx + dy * dy + dz * dz;
            const int8 take = isless(d, (float8)(worst)) & ((lane + k) < (int8)(e));
            if (any(take)) {
              // Inserting a value beyond lane K-1 only touches lanes that do not matter.
              if (take.s0) best = knn_insert8(best, d.s0);
              if (take.s1) best = knn_insert8(best, d.s1);
              if (take.s2) best = knn_insert8(best, d.s2);
              if (take.s3) best = knn_insert8(best, d.s3);
              if (take.s4) best = knn_insert8(best, d.s4);
              if (take.s5) best = knn_insert8(best, d.s5);
              if (take.s6) best = knn_insert8(best, d.s6);
              if (take.s7) best = knn_insert8(best, d.s7);
              const float8 w8 = select((float8)(-KNN_INF), best, in_k);  // worst kept = max of lanes < K
              const float4 w4 = fmax(w8.lo, w8.hi);
              const float2 w2 = fmax(w4.lo, w4.hi);
              worst = fmax(w2.x, w2.y);
            }
          }
#endif
        }
      }
    }
    // Lower bound on the distance to any cell outside the visited box (only interior faces count).
    float bound = KNN_INF;
    if (cx - r > 0) bound = fmin(bound, q.x - (ox + (float)(cx - r) * h));
    if (cx + r < nx - 1) bound = fmin(bound, ox + (float)(cx + r + 1) * h - q.x);
    if (cy - r > 0) bound = fmin(bound, q.y - (oy + (float)(cy - r) * h));
    if (cy + r < ny - 1) bound = fmin(bound, oy + (float)(cy + r + 1) * h - q.y);
    if (cz - r > 0) bound = fmin(bound, q.z - (oz + (float)(cz - r) * h));
    if (cz + r < nz - 1) bound = fmin(bound, oz + (float)(cz + r + 1) * h - q.z);
    if (bound >= KNN_INF) break;  // the whole grid has been visited
    bound = fmax(bound - eps, 0.f);
    if (worst < bound * bound) break;
  }
#if KNN_K == 1
  // Merge the lanes: smallest distance, then the lowest slot.
  const float4 m4 = fmin(b8.lo, b8.hi);
  const float2 m2 = fmin(m4.lo, m4.hi);
  const float bs = fmin(m2.x, m2.y);
  const int8 cand = select((int8)(0x7fffffff), p8, (b8 == (float8)(bs)) & (p8 >= (int8)(0)));
  const int4 c4 = min(cand.lo, cand.hi);
  const int2 c2 = min(c4.lo, c4.hi);
  const int pm = min(c2.x, c2.y);
  *slot_out = pm == 0x7fffffff ? -1 : pm;
  return (float8)(bs);
#else
  *slot_out = -1;
  return best;
#endif
}

// The nearest grid point of v for frame f: writes its index within the frame (-1: none) and squared
// distance to idx/d2[at].
inline void knn_nearest_to(float3 v, uint f, __global const float* params, __global const int* cell_start,
                           const uint ccap, __global const float* sorted_xyz, const uint spad,
                           __global const int* sorted_id, const uint tpad, __global int* idx, __global float* d2,
                           const uint at) {
  int slot;
  const float8 best =
      knn_search(v, params + f * 8, cell_start + f * (ccap + 1), sorted_xyz + f * 3 * spad, spad, &slot);
  idx[at] = slot >= 0 ? sorted_id[f * tpad + slot] : -1;
  d2[at] = best.s0;
}

// Nearest neighbour (K = 1): for query i of frame f, index (within the frame) and squared distance
// of the closest grid point -> idx/d2[f*out_pad + i].
__kernel void skirt_knn_query(__global const float* q, const uint qfs, const uint qcs, __global const int* qcounts,
                              __global const float* params, __global const int* cell_start, const uint ccap,
                              __global const float* sorted_xyz, const uint spad, __global const int* sorted_id,
                              const uint tpad, __global int* idx, __global float* d2, const uint out_pad) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= (uint)qcounts[f]) return;
  const float3 v = (float3)(q[f * qfs + i], q[f * qfs + qcs + i], q[f * qfs + 2 * qcs + i]);
  knn_nearest_to(v, f, params, cell_start, ccap, sorted_xyz, spad, sorted_id, tpad, idx, d2, f * out_pad + i);
}

// Nearest neighbour of another grid's points, visited in that grid's cell order (coherent memory
// access): query slot k of frame f is point qid[f*qpad + k]; results go to idx/d2[f*out_pad + qid].
__kernel void skirt_knn_query_sorted(__global const float* qxyz, const uint qspad, __global const int* qid,
                                     const uint qpad, __global const int* qcounts, __global const float* params,
                                     __global const int* cell_start, const uint ccap, __global const float* sorted_xyz,
                                     const uint spad, __global const int* sorted_id, const uint tpad, __global int* idx,
                                     __global float* d2, const uint out_pad) {
  const uint k = get_global_id(0), f = get_global_id(1);
  if (k >= (uint)qcounts[f]) return;
  __global const float* qx = qxyz + f * 3 * qspad;
  const float3 v = (float3)(qx[k], qx[qspad + k], qx[2 * qspad + k]);
  const uint i = (uint)qid[f * qpad + k];
  knn_nearest_to(v, f, params, cell_start, ccap, sorted_xyz, spad, sorted_id, tpad, idx, d2, f * out_pad + i);
}

// kNN radius (compile with KNN_K = 5 for the reference; 2 <= KNN_K <= 8): the mean Euclidean distance
// to neighbours 1..K-1 of the K nearest including the point itself -> radius[f*out_pad + i].
__kernel void skirt_knn_radius(__global const float* q, const uint qfs, const uint qcs, __global const int* qcounts,
                               __global const float* params, __global const int* cell_start, const uint ccap,
                               __global const float* sorted_xyz, const uint spad, __global float* radius,
                               const uint out_pad) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= (uint)qcounts[f]) return;
  const float3 v = (float3)(q[f * qfs + i], q[f * qfs + qcs + i], q[f * qfs + 2 * qcs + i]);
  int slot;
  const float8 best =
      knn_search(v, params + f * 8, cell_start + f * (ccap + 1), sorted_xyz + f * 3 * spad, spad, &slot);
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  const float8 r = select((float8)(0.f), sqrt(best), (lane >= (int8)(1)) & (lane < (int8)(KNN_K)));
  const float4 r4 = r.lo + r.hi;
  const float2 r2 = r4.lo + r4.hi;
  radius[f * out_pad + i] = (r2.x + r2.y) / (float)(KNN_K - 1);
}

// kNN radius of the grid's own points, visited in cell order (coherent memory access); results go to
// radius[f*out_pad + original index].
__kernel void skirt_knn_radius_self(__global const int* counts, __global const float* params,
                                    __global const int* cell_start, const uint ccap, __global const float* sorted_xyz,
                                    const uint spad, __global const int* sorted_id, const uint tpad,
                                    __global float* radius, const uint out_pad) {
  const uint k = get_global_id(0), f = get_global_id(1);
  if (k >= (uint)counts[f]) return;
  __global const float* sx = sorted_xyz + f * 3 * spad;
  const float3 v = (float3)(sx[k], sx[spad + k], sx[2 * spad + k]);
  int slot;
  const float8 best = knn_search(v, params + f * 8, cell_start + f * (ccap + 1), sx, spad, &slot);
  const int8 lane = (int8)(0, 1, 2, 3, 4, 5, 6, 7);
  const float8 r = select((float8)(0.f), sqrt(best), (lane >= (int8)(1)) & (lane < (int8)(KNN_K)));
  const float4 r4 = r.lo + r.hi;
  const float2 r2 = r4.lo + r4.hi;
  radius[f * out_pad + sorted_id[f * tpad + k]] = (r2.x + r2.y) / (float)(KNN_K - 1);
}
