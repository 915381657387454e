// geom_loss.cl: the SkiRT point losses with their gradients, pass 1 of a two-pass reduction.
// Each work-group sums its points' values into partial[f*groups + group] (pass 2: geom_reduce.cl).
// Launch: 2-D, dim 0 over points (a power-of-two local size), dim 1 over frames (local 1).
// Fields use strides: element (frame f, channel c, point i) is at f*fs + c*cs + i; per-point arrays
// (nearest indices, weights) are [f*pad + i]. Gradients are accumulated: grad += gs * dTerm/dx, with
// gs = gscale, or gscale / counts[f] when gs_per_frame (a mean of per-frame means).
// Optional inputs (weight, grad) come with a has_* flag; unused pointers get a dummy buffer.
// Nearest indices are checked against the other set's counts: the searches give -1 when every distance
// is NaN (a NaN/Inf point), and such a point makes its term NaN (no gradient, no read out of bounds).

inline void geom_write_partial(__global float* partial, __local float* s, float v) {
  const float total = skirt_group_sum(s, v);
  if (get_local_id(0) == 0) partial[get_group_id(1) * get_num_groups(0) + get_group_id(0)] = total;
}

// torch's sign: -1, 0, +1 (the L1 gradient at 0 is 0).
inline float geom_sign(float x) { return x > 0.f ? 1.f : (x < 0.f ? -1.f : 0.f); }

// Whether a nearest index selects one of the frame's `tcounts[f]` points.
inline bool geom_index_ok(int k, __global const int* tcounts, uint f) { return k >= 0 && k < tcounts[f]; }

// Point i of frame f (its set has counts[f] points, per-point arrays of stride pad) and its nearest point
// in the other set (tcounts[f] points): the nearest index, kGeomNone past the frame's points (no term),
// kGeomNan for an index that selects nothing (a NaN/Inf point: the term is NaN).
#define kGeomNone (-1)
#define kGeomNan (-2)
inline int geom_match(uint i, uint f, __global const int* counts, uint pad, __global const int* nn,
                      __global const int* tcounts) {
  if (i >= (uint)counts[f]) return kGeomNone;
  const int k = nn[f * pad + i];
  return geom_index_ok(k, tcounts, f) ? k : kGeomNan;
}

inline float geom_weight(__global const float* weight, int has_weight, uint at) {
  return has_weight ? weight[at] : 1.f;
}

inline float geom_gs(float gscale, int per_frame, __global const int* counts, uint f) {
  return per_frame ? gscale / (float)counts[f] : gscale;
}

// s2m: for scan point j with nearest prediction p = pred[nn[j]]: w_j * |q_j - p|^2.
// Gradient to predictions (scattered with atomics: several scan points can share a prediction).
__kernel void skirt_geom_s2m(__global const float* scan, const uint sfs, const uint scs, __global const int* scounts,
                             const uint spad, __global const float* pred, const uint pfs, const uint pcs,
                             __global const int* pcounts, __global const int* nn, __global const float* weight,
                             const int has_weight, __global float* grad, const int has_grad, const float gscale,
                             const int gs_per_frame, __global float* partial, __local float* scratch) {
  const uint j = get_global_id(0), f = get_global_id(1);
  const int p = geom_match(j, f, scounts, spad, nn, pcounts);
  float v = p == kGeomNan ? NAN : 0.f;
  if (p >= 0) {
    const float w = geom_weight(weight, has_weight, f * spad + j);
    float d[3], s = 0.f;
    for (int c = 0; c < 3; ++c) {
      d[c] = pred[f * pfs + c * pcs + p] - scan[f * sfs + c * scs + j];
      s += d[c] * d[c];
    }
    v = w * s;
    if (has_grad) {
      const float g = 2.f * w * geom_gs(gscale, gs_per_frame, scounts, f);
      for (int c = 0; c < 3; ++c) skirt_atomic_add_f(grad + f * pfs + c * pcs + p, g * d[c]);
    }
  }
  geom_write_partial(partial, scratch, v);
}

// m2s point-to-plane: for prediction i with nearest scan point q (normal n): w_i * ((q - p_i) . n)^2.
__kernel void skirt_geom_m2s_plane(__global const float* pred, const uint pfs, const uint pcs,
                                   __global const int* pcounts, const uint ppad, __global const float* scan,
                                   __global const float* scan_n, const uint sfs, const uint scs,
                                   __global const int* scounts, __global const int* nn, __global const float* weight,
                                   const int has_weight, __global float* grad, const int has_grad, const float gscale,
                                   const int gs_per_frame, __global float* partial, __local float* scratch) {
  const uint i = get_global_id(0), f = get_global_id(1);
  const int q = geom_match(i, f, pcounts, ppad, nn, scounts);
  float v = q == kGeomNan ? NAN : 0.f;
  if (q >= 0) {
    const float w = geom_weight(weight, has_weight, f * ppad + i);
    float n[3], r = 0.f;
    for (int c = 0; c < 3; ++c) {
      n[c] = scan_n[f * sfs + c * scs + q];
      r += (scan[f * sfs + c * scs + q] - pred[f * pfs + c * pcs + i]) * n[c];
    }
    v = w * r * r;
    if (has_grad) {
      const float g = -2.f * w * r * geom_gs(gscale, gs_per_frame, pcounts, f);
      for (int c = 0; c < 3; ++c) grad[f * pfs + c * pcs + i] += g * n[c];
    }
  }
  geom_write_partial(partial, scratch, v);
}

// Normal L1 matched prediction -> scan: w_i * sum_c |n_pred_ic - n_scan[nn[i]]_c| (divide by 3 in pass 2).
__kernel void skirt_geom_normal_l1(__global const float* pn, const uint pfs, const uint pcs,
                                   __global const int* pcounts, const uint ppad, __global const float* scan_n,
                                   const uint sfs, const uint scs, __global const int* scounts, __global const int* nn,
                                   __global const float* weight, const int has_weight, __global float* grad,
                                   const int has_grad, const float gscale, const int gs_per_frame,
                                   __global float* partial, __local float* scratch) {
  const uint i = get_global_id(0), f = get_global_id(1);
  const int q = geom_match(i, f, pcounts, ppad, nn, scounts);
  float v = q == kGeomNan ? NAN : 0.f;
  if (q >= 0) {
    const float w = geom_weight(weight, has_weight, f * ppad + i);
    const float g = w * geom_gs(gscale, gs_per_frame, pcounts, f);
    for (int c = 0; c < 3; ++c) {
      const float e = pn[f * pfs + c * pcs + i] - scan_n[f * sfs + c * scs + q];
      v += fabs(e);
      if (has_grad) grad[f * pfs + c * pcs + i] += g * geom_sign(e);
    }
    v *= w;
  }
  geom_write_partial(partial, scratch, v);
}

// Squares of a C-channel field: w_i * sum_c x_ic^2 (the displacement regulariser, L_reproj) for p == 2;
// otherwise the p-th power of the Euclidean norm, w_i * |x_i|^p (L_reproj as the paper's Eq. 10 with
// p = 1), with gradient w p |x|^(p-2) x, taken as 0 at x = 0.
__kernel void skirt_geom_sq(__global const float* x, const uint fs, const uint cs, const int channels,
                            __global const int* counts, const uint pad, const float p, __global const float* weight,
                            const int has_weight, __global float* grad, const int has_grad, const float gscale,
                            const int gs_per_frame, __global float* partial, __local float* scratch) {
  const uint i = get_global_id(0), f = get_global_id(1);
  float v = 0.f;
  if (i < (uint)counts[f]) {
    const float w = geom_weight(weight, has_weight, f * pad + i);
    const float gs = geom_gs(gscale, gs_per_frame, counts, f);
    for (int c = 0; c < channels; ++c) {
      const float e = x[f * fs + c * cs + i];
      v += e * e;
      if (has_grad && p == 2.f) grad[f * fs + c * cs + i] += 2.f * w * gs * e;
    }
    if (p != 2.f) {
      const float n = sqrt(v);
      v = p == 1.f ? n : pow(n, p);  // pow is slow on CPU runtimes: the paper's p = 1 skips it
      if (has_grad && n > 0.f) {
        const float g = w * (p == 1.f ? 1.f / n : p * pow(n, p - 2.f)) * gs;
        for (int c = 0; c < channels; ++c) grad[f * fs + c * cs + i] += g * x[f * fs + c * cs + i];
      }
    }
    v *= w;
  }
  geom_write_partial(partial, scratch, v);
}

// L1 between two C-channel fields of the same layout: w_i * sum_c |a_ic - b_ic| (L_LBS); gradient to a.
__kernel void skirt_geom_l1(__global const float* a, __global const float* b, const uint fs, const uint cs,
                            const int channels, __global const int* counts, const uint pad,
                            __global const float* weight, const int has_weight, __global float* grad,
                            const int has_grad, const float gscale, const int gs_per_frame, __global float* partial,
                            __local float* scratch) {
  const uint i = get_global_id(0), f = get_global_id(1);
  float v = 0.f;
  if (i < (uint)counts[f]) {
    const float w = geom_weight(weight, has_weight, f * pad + i);
    const float g = w * geom_gs(gscale, gs_per_frame, counts, f);
    for (int c = 0; c < channels; ++c) {
      const float e = a[f * fs + c * cs + i] - b[f * fs + c * cs + i];
      v += fabs(e);
      if (has_grad) grad[f * fs + c * cs + i] += g * geom_sign(e);
    }
    v *= w;
  }
  geom_write_partial(partial, scratch, v);
}

// Squares of a flat array of n floats (the latent-code L2); 1-D launch, dim 1 of size 1.
__kernel void skirt_geom_sq_flat(__global const float* x, const uint n, __global float* grad, const int has_grad,
                                 const float gscale, __global float* partial, __local float* scratch) {
  const uint i = get_global_id(0);
  float v = 0.f;
  if (i < n) {
    const float e = x[i];
    v = e * e;
    if (has_grad) grad[i] += 2.f * gscale * e;
  }
  geom_write_partial(partial, scratch, v);
}

// Moments of a per-point array [f*pad + i]: x, or (x - stats[center_slot])^2 when center_slot >= 0.
__kernel void skirt_geom_moment(__global const float* x, __global const int* counts, const uint pad,
                                __global const float* stats, const int center_slot, __global float* partial,
                                __local float* scratch) {
  const uint i = get_global_id(0), f = get_global_id(1);
  float v = 0.f;
  if (i < (uint)counts[f]) {
    v = x[f * pad + i];
    if (center_slot >= 0) {
      const float e = v - stats[center_slot];
      v = e * e;
    }
  }
  geom_write_partial(partial, scratch, v);
}
