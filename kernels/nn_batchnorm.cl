// nn_batchnorm.cl: batch normalisation over a generic strided layout with an optional fused
// activation after it. Channel c's elements are x[off + b*bstride + c*cstride + i], b < B, i < L:
// BatchNorm1d on point features [c][ld] uses B = 1, L = n valid columns, cstride = ld (padding never
// enters the statistics); BatchNorm2d on NCHW maps uses L = H*W, cstride = H*W, bstride = the
// batch stride. An optional per-channel bias (the preceding layer's, not yet added) is folded in.
// Statistics are two-pass reductions: per-chunk partial sums, then one work-item per channel.

//@requires nn_activation

// Batch statistics in two barrier-free passes (PoCL runs reductions with local barriers slowly):
// skirt_nn_bn_partial: work-item g = p*LANES + lane of channel c sums elements lane, lane + LANES, ...
// of chunk p (so the LANES work-items of a group read contiguous memory); launch (P*LANES, C), local
// (LANES, 1); part[(c*P*LANES + g)*2 + {0,1}] = sums of d and d^2 with d = x - x[c][0] (shifted sums
// keep the variance accurate when |mean| >> std).
#define LANES 16
__kernel void skirt_nn_bn_partial(__global const float* x, uint x_off, uint bstride, uint cstride, uint L, uint B,
                                  uint C, uint P, __global float* part) {
  uint g = get_global_id(0), c = get_global_id(1);
  if (g >= P * LANES || c >= C) return;
  uint p = g / LANES, lane = g % LANES;
  __global const float* xc = x + x_off + (size_t)c * cstride;
  float shift = xc[0];
  uint chunk = (L + P - 1) / P, i0 = min(L, p * chunk), i1 = min(L, i0 + chunk);
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = xc + (size_t)b * bstride;
    for (uint i = i0 + lane; i < i1; i += LANES) {
      float d = xb[i] - shift;
      s1 += d;
      s2 += d * d;
    }
  }
  part[((size_t)c * P * LANES + g) * 2] = s1;
  part[((size_t)c * P * LANES + g) * 2 + 1] = s2;
}

// stats[c] = mean (bias included), stats[C + c] = 1/sqrt(biased var + eps) from the partial sums.
// With update != 0, running[rm + c] and running[rv + c] move by `momentum` (unbiased variance).
__kernel void skirt_nn_bn_stats(__global const float* x, uint x_off, uint cstride, uint L, uint B, uint C, uint P,
                                __global const float* part, __global const float* bias, uint b_off, int has_bias,
                                __global float* stats, __global float* running, uint rm_off, uint rv_off, int update,
                                float momentum, float eps) {
  uint c = get_global_id(0);
  if (c >= C) return;
  float s1 = 0.f, s2 = 0.f;
  for (uint p = 0; p < P; ++p) {
    s1 += part[(c * P + p) * 2];
    s2 += part[(c * P + p) * 2 + 1];
  }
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

// y = act(gamma * (x + bias - mean) * rstd + beta); 3-D launch (L, C, B). y may alias x.
__kernel void skirt_nn_bn_apply(__global const float* x, uint x_off, uint x_bs, uint x_cs, __global float* y,
                                uint y_off, uint y_bs, uint y_cs, uint L, uint C, uint B, __global const float* bias,
                                uint b_off, int has_bias, __global const float* stats, __global const float* params,
                                uint g_off, uint be_off, int affine, int act, float p0, float p1) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= L || c >= C || b >= B) return;
  float v = x[x_off + b * x_bs + c * x_cs + i] + (has_bias ? bias[b_off + c] : 0.f);
  float z = (v - stats[c]) * stats[C + c];
  if (affine) z = params[g_off + c] * z + params[be_off + c];
  y[y_off + b * y_bs + c * y_cs + i] = nn_act(act, z, p0, p1);
}

// Backward partial sums per (channel, chunk): part[(c*P + p)*2] = sum dz, [+1] = sum dz * xhat, where
// dz = dy * act'(z); same lane layout as skirt_nn_bn_partial.
__kernel void skirt_nn_bn_grad_partial(__global const float* x, uint x_off, uint x_bs, uint x_cs,
                                       __global const float* dy, uint dy_off, uint dy_bs, uint dy_cs, uint L, uint B,
                                       uint C, uint P, __global const float* bias, uint b_off, int has_bias,
                                       __global const float* stats, __global const float* params, uint g_off,
                                       uint be_off, int affine, int act, float p0, float p1, __global float* part) {
  uint g = get_global_id(0), c = get_global_id(1);
  if (g >= P * LANES || c >= C) return;
  uint p = g / LANES, lane = g % LANES;
  float mean = stats[c], rstd = stats[C + c];
  float bc = has_bias ? bias[b_off + c] : 0.f;
  float gam = affine ? params[g_off + c] : 1.f, bet = affine ? params[be_off + c] : 0.f;
  uint chunk = (L + P - 1) / P, i0 = min(L, p * chunk), i1 = min(L, i0 + chunk);
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = x + x_off + (size_t)b * x_bs + (size_t)c * x_cs;
    __global const float* gb = dy + dy_off + (size_t)b * dy_bs + (size_t)c * dy_cs;
    for (uint i = i0 + lane; i < i1; i += LANES) {
      float xh = (xb[i] + bc - mean) * rstd;
      float dz = gb[i] * nn_act_grad(act, gam * xh + bet, p0, p1);
      s1 += dz;
      s2 += dz * xh;
    }
  }
  part[((size_t)c * P * LANES + g) * 2] = s1;
  part[((size_t)c * P * LANES + g) * 2 + 1] = s2;
}

// red[c] = sum dz, red[C + c] = sum dz * xhat; with affine, grads[gamma] += sum dz*xhat, grads[beta] += sum dz.
__kernel void skirt_nn_bn_grad_stats(uint C, uint P, __global const float* part, __global float* red, int affine,
                                     __global float* grads, uint g_off, uint be_off) {
  uint c = get_global_id(0);
  if (c >= C) return;
  float s1 = 0.f, s2 = 0.f;
  for (uint p = 0; p < P; ++p) {
    s1 += part[(c * P + p) * 2];
    s2 += part[(c * P + p) * 2 + 1];
  }
  red[c] = s1;
  red[C + c] = s2;
  if (affine) {
    grads[g_off + c] += s2;
    grads[be_off + c] += s1;
  }
}

// dx = gamma * rstd * (dz - training * (sum dz + xhat * sum dz*xhat) / count); 3-D launch (L, C, B).
// dx may alias dy.
__kernel void skirt_nn_bn_apply_backward(__global const float* x, uint x_off, uint x_bs, uint x_cs,
                                         __global const float* dy, uint dy_off, uint dy_bs, uint dy_cs,
                                         __global float* dx, uint dx_off, uint dx_bs, uint dx_cs, uint L, uint C,
                                         uint B, __global const float* bias, uint b_off, int has_bias,
                                         __global const float* stats, __global const float* params, uint g_off,
                                         uint be_off, int affine, int act, float p0, float p1,
                                         __global const float* red, int training) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= L || c >= C || b >= B) return;
  float rstd = stats[C + c];
  float xh = (x[x_off + b * x_bs + c * x_cs + i] + (has_bias ? bias[b_off + c] : 0.f) - stats[c]) * rstd;
  float gam = affine ? params[g_off + c] : 1.f, bet = affine ? params[be_off + c] : 0.f;
  float dz = dy[dy_off + b * dy_bs + c * dy_cs + i] * nn_act_grad(act, gam * xh + bet, p0, p1);
  if (training) {
    float inv_cnt = 1.f / ((float)L * (float)B);
    dz -= (red[c] + xh * red[C + c]) * inv_cnt;
  }
  dx[dx_off + b * dx_bs + c * dx_cs + i] = gam * rstd * dz;
}
