// geom_reduce.cl: pass 2 of the loss reductions (per-frame partial sums -> per-frame means and one
// scalar slot) and the point-adaptive weights from kNN radii.

#ifndef GEOM_RWG
#define GEOM_RWG 128
#endif

// One work-group of GEOM_RWG. partial is [frames][groups]. With flat_count > 0 there is one frame of
// flat_count elements (counts unused). Frame mean m_f = sum_f / (count_f * comp_div).
// mode 0: out[slot] = sum_f sum_f / (sum_f count_f * comp_div) (mean over every point of the batch);
// mode 1: out[slot] = mean_f m_f (per-frame means averaged over frames, as the evaluation does).
// frame_out[f] = m_f when has_frame_out.
__kernel void skirt_geom_reduce(__global const float* partial, const uint groups, const uint frames,
                                __global const int* counts, const int flat_count, const float comp_div, const int mode,
                                __global float* frame_out, const int has_frame_out, __global float* out,
                                const uint slot, __local float* scratch) {
  const uint lid = get_local_id(0);
  float total = 0.f, mean_sum = 0.f, points = 0.f;
  for (uint f = 0; f < frames; ++f) {
    float s = 0.f;
    for (uint g = lid; g < groups; g += GEOM_RWG) s += partial[f * groups + g];
    scratch[lid] = s;
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint o = GEOM_RWG / 2; o > 0; o >>= 1) {
      if (lid < o) scratch[lid] += scratch[lid + o];
      barrier(CLK_LOCAL_MEM_FENCE);
    }
    const float sum_f = scratch[0];
    barrier(CLK_LOCAL_MEM_FENCE);
    const float n_f = flat_count > 0 ? (float)flat_count : (float)counts[f];
    const float m_f = sum_f / (n_f * comp_div);
    total += sum_f;
    points += n_f;
    mean_sum += m_f;
    if (lid == 0 && has_frame_out) frame_out[f] = m_f;
  }
  if (lid == 0) out[slot] = mode == 0 ? total / (points * comp_div) : mean_sum / (float)frames;
}

// Point-adaptive weights from radii d (per-point [f*pad + i]), with the batch mean at stats[mean_slot] and
// the biased variance at stats[var_slot]; std is the unbiased one (torch.std), n_total points.
// binary: 1 if d < mean + std else 0; smooth: 2^(-z/2), z = (d - mean)/std clamped at 20 (z = 0 if std = 0).
// Padding entries get weight 0.
__kernel void skirt_geom_adaptive_weights(__global const float* d, __global const int* counts, const uint pad,
                                          __global const float* stats, const uint mean_slot, const uint var_slot,
                                          const float n_total, const int binary, __global float* w) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= pad) return;
  if (i >= (uint)counts[f]) {
    w[f * pad + i] = 0.f;
    return;
  }
  const float mean = stats[mean_slot];
  const float sd = n_total > 1.f ? sqrt(stats[var_slot] * n_total / (n_total - 1.f)) : 0.f;
  const float x = d[f * pad + i];
  if (binary) {
    w[f * pad + i] = x < mean + sd ? 1.f : 0.f;
  } else {
    const float z = sd > 0.f ? fmin((x - mean) / sd, 20.f) : 0.f;
    w[f * pad + i] = exp2(-0.5f * z);
  }
}
