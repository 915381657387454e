// geom_reduce.cl: pass 2 of the loss reductions (per-frame partial sums -> per-frame means and one
// scalar slot), per-frame moments, and the point-adaptive weights from kNN radii.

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
    const float sum_f = skirt_group_sum(scratch, s);
    const float n_f = flat_count > 0 ? (float)flat_count : (float)counts[f];
    const float m_f = sum_f / (n_f * comp_div);
    total += sum_f;
    points += n_f;
    mean_sum += m_f;
    if (lid == 0 && has_frame_out) frame_out[f] = m_f;
  }
  if (lid == 0) out[slot] = mode == 0 ? total / (points * comp_div) : mean_sum / (float)frames;
}

// Per-frame mean and biased variance (two passes) of per-point x [f*pad + i], i < counts[f]; one
// work-group of GEOM_RWG per frame. frame_stats[2f] = mean, frame_stats[2f + 1] = variance.
__kernel void skirt_geom_frame_moments(__global const float* x, __global const int* counts, const uint pad,
                                       __global float* frame_stats, __local float* scratch) {
  const uint lid = get_local_id(0), f = get_group_id(0);
  const uint n = (uint)counts[f];
  __global const float* xf = x + (size_t)f * pad;
  float s = 0.f;
  for (uint i = lid; i < n; i += GEOM_RWG) s += xf[i];
  const float mean = skirt_group_sum(scratch, s) / (float)max(n, 1u);
  float q = 0.f;
  for (uint i = lid; i < n; i += GEOM_RWG) {
    const float e = xf[i] - mean;
    q += e * e;
  }
  const float var = skirt_group_sum(scratch, q) / (float)max(n, 1u);
  if (lid == 0) {
    frame_stats[2 * f] = mean;
    frame_stats[2 * f + 1] = var;
  }
}

// Point-adaptive weights from radii d (per-point [f*pad + i]), as the reference's
// get_adaptive_point_loss_weights with use_thres: the threshold is mean + std over the whole batch
// (mean at stats[mean_slot], biased variance at stats[var_slot], n_total points; std unbiased as
// torch.std), and points below it get weight 1. Above it, binary gives 0 and smooth 2^(-z/2) with
// z = (d - mean_f)/std_f from the point's own frame (frame_stats: [2f] mean, [2f + 1] biased variance,
// unused when binary), clamped at 20; z = 0 where std_f = 0. Padding entries get weight 0.
__kernel void skirt_geom_adaptive_weights(__global const float* d, __global const int* counts, const uint pad,
                                          __global const float* stats, const uint mean_slot, const uint var_slot,
                                          const float n_total, const int binary, __global const float* frame_stats,
                                          __global float* w) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= pad) return;
  const int n_f = counts[f];
  if (i >= (uint)n_f) {
    w[f * pad + i] = 0.f;
    return;
  }
  const float mean = stats[mean_slot];
  const float sd = n_total > 1.f ? sqrt(stats[var_slot] * n_total / (n_total - 1.f)) : 0.f;
  const float x = d[f * pad + i];
  if (x < mean + sd) {
    w[f * pad + i] = 1.f;
  } else if (binary) {
    w[f * pad + i] = 0.f;
  } else {
    const float nf = (float)n_f;
    const float sd_f = nf > 1.f ? sqrt(frame_stats[2 * f + 1] * nf / (nf - 1.f)) : 0.f;
    const float z = sd_f > 0.f ? fmin((x - frame_stats[2 * f]) / sd_f, 20.f) : 0.f;
    w[f * pad + i] = exp2(-0.5f * z);
  }
}
