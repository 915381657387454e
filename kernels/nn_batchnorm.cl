// nn_batchnorm.cl: batch normalisation over a generic strided layout with an optional fused
// activation after it. Channel c's elements are x[off + b*bstride + c*cstride + i], b < B, i < L:
// BatchNorm1d on point features [c][ld] uses B = 1, L = n valid columns, cstride = ld (padding never
// enters the statistics); BatchNorm2d on NCHW maps uses L = H*W, cstride = H*W, bstride = the
// batch stride. An optional per-channel bias (the preceding layer's, not yet added) is folded in.
// Statistics are two-pass reductions: per-chunk partial sums, then one work-item per channel.

//@requires nn_activation

// Sum of the 16 lanes of v (pairwise).
inline float skirt_nn_hsum16(float16 v) {
  float8 h = v.lo + v.hi;
  float4 q = h.lo + h.hi;
  return (q.x + q.y) + (q.z + q.w);
}

// Batch statistics in two barrier-free passes (PoCL runs reductions with local barriers slowly):
// skirt_nn_bn_partial: work-item (p, c) sums chunk p of channel c (contiguous, as float16 with a
// scalar tail); launch (P, C), local (1, 1); part[(c*P + p)*2 + {0,1}] = sums of d and d^2 with
// d = x - x[c][0] (shifted sums keep the variance accurate when |mean| >> std).
__kernel void skirt_nn_bn_partial(__global const float* x, uint x_off, uint bstride, uint cstride, uint L, uint B,
                                  uint C, uint P, __global float* part) {
  uint p = get_global_id(0), c = get_global_id(1);
  if (p >= P || c >= C) return;
  __global const float* xc = x + x_off + (size_t)c * cstride;
  const float shift = xc[0];
  uint chunk = (L + P - 1) / P, i0 = min(L, p * chunk), i1 = min(L, i0 + chunk);
  float16 v1 = 0.f, v2 = 0.f;
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = xc + (size_t)b * bstride;
    uint i = i0;
    for (; i + 16 <= i1; i += 16) {
      float16 d = vload16(0, xb + i) - shift;
      v1 += d;
      v2 = mad(d, d, v2);
    }
    for (; i < i1; ++i) {
      float d = xb[i] - shift;
      s1 += d;
      s2 = mad(d, d, s2);
    }
  }
  part[((size_t)c * P + p) * 2] = s1 + skirt_nn_hsum16(v1);
  part[((size_t)c * P + p) * 2 + 1] = s2 + skirt_nn_hsum16(v2);
}

// The two sums of channel c over its P partial pairs part[(c*P + p)*2 + {0, 1}], in a fixed order.
inline void bn_sum_partials(__global const float* part, uint c, uint P, float* s1, float* s2) {
  float a = 0.f, b = 0.f;
  for (uint p = 0; p < P; ++p) {
    a += part[(c * P + p) * 2];
    b += part[(c * P + p) * 2 + 1];
  }
  *s1 = a;
  *s2 = b;
}

// stats[c] = mean (bias included), stats[C + c] = 1/sqrt(biased var + eps) from the partial sums.
// With update != 0, running[rm + c] and running[rv + c] move by `momentum` (unbiased variance).
__kernel void skirt_nn_bn_stats(__global const float* x, uint x_off, uint cstride, uint L, uint B, uint C, uint P,
                                __global const float* part, __global const float* bias, uint b_off, int has_bias,
                                __global float* stats, __global float* running, uint rm_off, uint rv_off, int update,
                                float momentum, float eps) {
  uint c = get_global_id(0);
  if (c >= C) return;
  float s1, s2;
  bn_sum_partials(part, c, P, &s1, &s2);
  float cnt = (float)L * (float)B;
  float dm = s1 / cnt;
  float var = fmax(s2 / cnt - dm * dm, 0.f);
  float mean = x[x_off + (size_t)c * cstride] + dm + (has_bias ? bias[b_off + c] : 0.f);
  stats[c] = mean;
  stats[C + c] = 1.f / sqrt(var + eps);
  if (update) {
    float unbiased = cnt > 1.f ? var * cnt / (cnt - 1.f) : var;
    running[rm_off + c] = (1.f - momentum) * running[rm_off + c] + momentum * mean;
    running[rv_off + c] = (1.f - momentum) * running[rv_off + c] + momentum * unbiased;
  }
}

// Eval mode: stats from the running statistics.
__kernel void skirt_nn_bn_eval_stats(__global const float* running, uint rm_off, uint rv_off, __global float* stats,
                                     uint C, float eps) {
  uint c = get_global_id(0);
  if (c >= C) return;
  stats[c] = running[rm_off + c];
  stats[C + c] = 1.f / sqrt(running[rv_off + c] + eps);
}

// Elements per work-item of the apply passes: BN_RUN float16 groups. One group per work-item paid
// PoCL's per-work-item cost (the channel's scale and shift, the bounds) on every 16 elements: the
// forward apply with softplus ran at half the speed of the backward pass that evaluates the same
// activation derivative inside a loop.
#define BN_RUN 8

// y = act(gamma * (x + bias - mean) * rstd + beta); 3-D launch (ceil(L / (16 BN_RUN)), C, B): runs of
// 16 BN_RUN consecutive elements per work-item as float16 groups (PoCL leaves the per-element form
// scalar), a scalar tail. y may alias x.
__kernel void skirt_nn_bn_apply(__global const float* x, uint x_off, uint x_bs, uint x_cs, __global float* y,
                                uint y_off, uint y_bs, uint y_cs, uint L, uint C, uint B, __global const float* bias,
                                uint b_off, int has_bias, __global const float* stats, __global const float* params,
                                uint g_off, uint be_off, int affine, int act, float p0, float p1) {
  uint i0 = get_global_id(0) * 16 * BN_RUN, c = get_global_id(1), b = get_global_id(2);
  if (i0 >= L || c >= C || b >= B) return;
  const float rstd = stats[C + c], gam = affine ? params[g_off + c] : 1.f;
  const float scale = gam * rstd;
  const float shift = (affine ? params[be_off + c] : 0.f) + ((has_bias ? bias[b_off + c] : 0.f) - stats[c]) * scale;
  __global const float* xp = x + x_off + (size_t)b * x_bs + (size_t)c * x_cs;
  __global float* yp = y + y_off + (size_t)b * y_bs + (size_t)c * y_cs;
  const uint i1 = min(L, i0 + 16 * BN_RUN);
  uint i = i0;
  for (; i + 16 <= i1; i += 16)
    vstore16(nn_act(act, mad(vload16(0, xp + i), (float16)(scale), (float16)(shift)), p0, p1), 0, yp + i);
  for (; i < i1; ++i) yp[i] = nn_act(act, mad(xp[i], scale, shift), p0, p1);
}

// Backward partial sums per (chunk p, channel c): part[(c*P + p)*2] = sum dz, [+1] = sum dz * xhat,
// where dz = dy * act'(z); same layout and launch as skirt_nn_bn_partial. With write_dz, dz is also
// stored to dz_out (which may alias dy), so the apply pass need not evaluate act' a second time.
__kernel void skirt_nn_bn_grad_partial(__global const float* x, uint x_off, uint x_bs, uint x_cs,
                                       __global const float* dy, uint dy_off, uint dy_bs, uint dy_cs, uint L, uint B,
                                       uint C, uint P, __global const float* bias, uint b_off, int has_bias,
                                       __global const float* stats, __global const float* params, uint g_off,
                                       uint be_off, int affine, int act, float p0, float p1, __global float* part,
                                       __global float* dz_out, uint dz_off, uint dz_bs, uint dz_cs, int write_dz) {
  uint p = get_global_id(0), c = get_global_id(1);
  if (p >= P || c >= C) return;
  const float rstd = stats[C + c];
  const float xsh = ((has_bias ? bias[b_off + c] : 0.f) - stats[c]) * rstd;  // xhat = x * rstd + xsh
  const float gam = affine ? params[g_off + c] : 1.f, bet = affine ? params[be_off + c] : 0.f;
  uint chunk = (L + P - 1) / P, i0 = min(L, p * chunk), i1 = min(L, i0 + chunk);
  float16 v1 = 0.f, v2 = 0.f;
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = x + x_off + (size_t)b * x_bs + (size_t)c * x_cs;
    __global const float* gb = dy + dy_off + (size_t)b * dy_bs + (size_t)c * dy_cs;
    __global float* zb = dz_out + dz_off + (size_t)b * dz_bs + (size_t)c * dz_cs;
    uint i = i0;
    for (; i + 16 <= i1; i += 16) {
      float16 xh = mad(vload16(0, xb + i), (float16)(rstd), (float16)(xsh));
      float16 dz = vload16(0, gb + i) * nn_act_grad(act, mad(xh, (float16)(gam), (float16)(bet)), p0, p1);
      if (write_dz) vstore16(dz, 0, zb + i);
      v1 += dz;
      v2 = mad(dz, xh, v2);
    }
    for (; i < i1; ++i) {
      float xh = mad(xb[i], rstd, xsh);
      float dz = gb[i] * nn_act_grad(act, mad(xh, gam, bet), p0, p1);
      if (write_dz) zb[i] = dz;
      s1 += dz;
      s2 = mad(dz, xh, s2);
    }
  }
  part[((size_t)c * P + p) * 2] = s1 + skirt_nn_hsum16(v1);
  part[((size_t)c * P + p) * 2 + 1] = s2 + skirt_nn_hsum16(v2);
}

// red[c] = sum dz, red[C + c] = sum dz * xhat; with affine, grads[gamma] += sum dz*xhat, grads[beta] += sum dz.
// A folded-in bias of the preceding layer is this BN's parameter too: in eval mode (bias_grad) its gradient
// is sum dx = gamma * rstd * sum dz; in training mode it is exactly zero (the mean cancels it) and untouched.
__kernel void skirt_nn_bn_grad_stats(uint C, uint P, __global const float* part, __global float* red, int affine,
                                     __global float* grads, uint g_off, uint be_off, __global const float* params,
                                     __global const float* stats, uint b_off, int bias_grad) {
  uint c = get_global_id(0);
  if (c >= C) return;
  float s1, s2;
  bn_sum_partials(part, c, P, &s1, &s2);
  red[c] = s1;
  red[C + c] = s2;
  if (affine) {
    grads[g_off + c] += s2;
    grads[be_off + c] += s1;
  }
  if (bias_grad) grads[b_off + c] += (affine ? params[g_off + c] : 1.f) * stats[C + c] * s1;
}

// dx = gamma * rstd * (dz - training * (sum dz + xhat * sum dz*xhat) / count); 3-D launch
// (ceil(L/16), C, B), 16 elements per work-item as in skirt_nn_bn_apply. dx may alias dy.
__kernel void skirt_nn_bn_apply_backward(__global const float* x, uint x_off, uint x_bs, uint x_cs,
                                         __global const float* dy, uint dy_off, uint dy_bs, uint dy_cs,
                                         __global float* dx, uint dx_off, uint dx_bs, uint dx_cs, uint L, uint C,
                                         uint B, __global const float* bias, uint b_off, int has_bias,
                                         __global const float* stats, __global const float* params, uint g_off,
                                         uint be_off, int affine, int act, float p0, float p1,
                                         __global const float* red, int training) {
  uint i0 = get_global_id(0) * 16, c = get_global_id(1), b = get_global_id(2);
  if (i0 >= L || c >= C || b >= B) return;
  const float rstd = stats[C + c];
  const float xsh = ((has_bias ? bias[b_off + c] : 0.f) - stats[c]) * rstd;
  const float gam = affine ? params[g_off + c] : 1.f, bet = affine ? params[be_off + c] : 0.f;
  const float inv_cnt = training ? 1.f / ((float)L * (float)B) : 0.f;
  const float r0 = red[c] * inv_cnt, r1 = red[C + c] * inv_cnt, out = gam * rstd;
  __global const float* xp = x + x_off + (size_t)b * x_bs + (size_t)c * x_cs + i0;
  __global const float* gp = dy + dy_off + (size_t)b * dy_bs + (size_t)c * dy_cs + i0;
  __global float* dp = dx + dx_off + (size_t)b * dx_bs + (size_t)c * dx_cs + i0;
  if (i0 + 16 <= L) {
    float16 xh = mad(vload16(0, xp), (float16)(rstd), (float16)(xsh));
    float16 dz = vload16(0, gp) * nn_act_grad(act, mad(xh, (float16)(gam), (float16)(bet)), p0, p1);
    vstore16(out * (dz - mad(xh, (float16)(r1), (float16)(r0))), 0, dp);
  } else {
    for (uint i = 0; i < L - i0; ++i) {
      float xh = mad(xp[i], rstd, xsh);
      float dz = gp[i] * nn_act_grad(act, mad(xh, gam, bet), p0, p1);
      dp[i] = out * (dz - mad(xh, r1, r0));
    }
  }
}
