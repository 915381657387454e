// knn_brute.cl: exact nearest neighbour by brute force, one query per work-item, targets read as
// SoA float16 rows (x, y and z rows of a channel-first field). The baseline the grid is measured
// against, and a second device reference in the tests.
// Fields use strides: element (frame f, channel c, point i) lives at f*fs + c*cs + i.

#define KNN_BRUTE_INF 3.0e38f

__kernel void skirt_knn_brute(__global const float* q, const uint qfs, const uint qcs, __global const int* qcounts,
                              __global const float* t, const uint tfs, const uint tcs, __global const int* tcounts,
                              __global int* idx, __global float* d2, const uint out_pad) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= (uint)qcounts[f]) return;
  const float qx = q[f * qfs + i], qy = q[f * qfs + qcs + i], qz = q[f * qfs + 2 * qcs + i];
  __global const float* tx = t + f * tfs;
  __global const float* ty = tx + tcs;
  __global const float* tz = tx + 2 * tcs;
  const int n = tcounts[f], n16 = n & ~15;
  // Per-lane running best; lane l of chunk k holds point k + l, so ties resolve to the lower index below.
  float16 best = (float16)(KNN_BRUTE_INF);
  int16 bidx = (int16)(-1);
  const int16 lane = (int16)(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  for (int k = 0; k < n16; k += 16) {
    const float16 dx = vload16(0, tx + k) - qx, dy = vload16(0, ty + k) - qy, dz = vload16(0, tz + k) - qz;
    const float16 d = dx * dx + dy * dy + dz * dz;
    const int16 better = isless(d, best);
    best = select(best, d, better);
    bidx = select(bidx, lane + k, better);
  }
  float bd = KNN_BRUTE_INF;
  int bi = -1;
  const float bl[16] = {best.s0, best.s1, best.s2, best.s3, best.s4, best.s5, best.s6, best.s7,
                        best.s8, best.s9, best.sa, best.sb, best.sc, best.sd, best.se, best.sf};
  const int il[16] = {bidx.s0, bidx.s1, bidx.s2, bidx.s3, bidx.s4, bidx.s5, bidx.s6, bidx.s7,
                      bidx.s8, bidx.s9, bidx.sa, bidx.sb, bidx.sc, bidx.sd, bidx.se, bidx.sf};
  for (int l = 0; l < 16; ++l)
    if (il[l] >= 0 && (bl[l] < bd || (bl[l] == bd && il[l] < bi))) {
      bd = bl[l];
      bi = il[l];
    }
  for (int k = n16; k < n; ++k) {
    const float dx = tx[k] - qx, dy = ty[k] - qy, dz = tz[k] - qz;
    const float d = dx * dx + dy * dy + dz * dz;
    if (d < bd) {
      bd = d;
      bi = k;
    }
  }
  idx[f * out_pad + i] = bi;
  d2[f * out_pad + i] = bd;
}
