// nn_batchnorm.cl: batch normalisation over a generic strided layout with an optional fused
// activation after it. Channel c's elements are x[off + b*bstride + c*cstride + i], b < B, i < L:
// BatchNorm1d on point features [c][ld] uses B = 1, L = n valid columns, cstride = ld (padding never
// enters the statistics); BatchNorm2d on NCHW maps uses L = H*W, cstride = H*W, bstride = the
// batch stride. An optional per-channel bias (the preceding layer's, not yet added) is folded in.
// Statistics kernels run one work-group per channel with a power-of-two local size.

#define ACT_NONE 0
#define ACT_SOFTPLUS 1
#define ACT_LEAKY 2

inline float bn_act(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    return bx > p1 ? x : log1p(exp(bx)) / p0;
  }
  if (kind == ACT_LEAKY) return x > 0.f ? x : p0 * x;
  return x;
}

inline float bn_act_grad(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    if (bx > p1) return 1.f;
    float z = exp(bx);
    return z / (z + 1.f);
  }
  if (kind == ACT_LEAKY) return x > 0.f ? 1.f : p0;
  return 1.f;
}

// Tree reduction of two values per work-item in local memory (size 2 * local size).
inline void bn_reduce2(__local float* s, uint lid, uint ls, float a, float b) {
  s[lid] = a;
  s[ls + lid] = b;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint h = ls / 2; h > 0; h >>= 1) {
    if (lid < h) {
      s[lid] += s[lid + h];
      s[ls + lid] += s[ls + lid + h];
    }
    barrier(CLK_LOCAL_MEM_FENCE);
  }
}

// Batch statistics: stats[c] = mean (bias included), stats[C + c] = 1/sqrt(biased var + eps).
// With update != 0, running[rm + c] and running[rv + c] move by `momentum` (unbiased variance).
__kernel void skirt_nn_bn_stats(__global const float* x, uint x_off, uint bstride, uint cstride, uint L, uint B,
                                uint C, __global const float* bias, uint b_off, int has_bias, __global float* stats,
                                __global float* running, uint rm_off, uint rv_off, int update, float momentum,
                                float eps, __local float* scratch) {
  uint c = get_group_id(0), lid = get_local_id(0), ls = get_local_size(0);
  __global const float* xc = x + x_off + (size_t)c * cstride;
  float shift = xc[0];  // shifted sums keep the variance accurate when |mean| >> std
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = xc + (size_t)b * bstride;
    for (uint i = lid; i < L; i += ls) {
      float d = xb[i] - shift;
      s1 += d;
      s2 += d * d;
    }
  }
  bn_reduce2(scratch, lid, ls, s1, s2);
  if (lid != 0) return;
  float cnt = (float)L * (float)B;
  float dm = scratch[0] / cnt;
  float var = fmax(scratch[ls] / cnt - dm * dm, 0.f);
  float mean = shift + dm + (has_bias ? bias[b_off + c] : 0.f);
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
  y[y_off + b * y_bs + c * y_cs + i] = bn_act(act, z, p0, p1);
}

// Backward sums per channel: red[c] = sum dz, red[C + c] = sum dz * xhat, where dz = dy * act'(z).
// With affine, grads[g] += sum dz * xhat and grads[beta] += sum dz.
__kernel void skirt_nn_bn_grad_stats(__global const float* x, uint x_off, uint x_bs, uint x_cs,
                                     __global const float* dy, uint dy_off, uint dy_bs, uint dy_cs, uint L, uint B,
                                     uint C, __global const float* bias, uint b_off, int has_bias,
                                     __global const float* stats, __global const float* params, uint g_off,
                                     uint be_off, int affine, int act, float p0, float p1, __global float* red,
                                     __global float* grads, __local float* scratch) {
  uint c = get_group_id(0), lid = get_local_id(0), ls = get_local_size(0);
  float mean = stats[c], rstd = stats[C + c];
  float bc = has_bias ? bias[b_off + c] : 0.f;
  float gam = affine ? params[g_off + c] : 1.f, bet = affine ? params[be_off + c] : 0.f;
  float s1 = 0.f, s2 = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xb = x + x_off + (size_t)b * x_bs + (size_t)c * x_cs;
    __global const float* gb = dy + dy_off + (size_t)b * dy_bs + (size_t)c * dy_cs;
    for (uint i = lid; i < L; i += ls) {
      float xh = (xb[i] + bc - mean) * rstd;
      float dz = gb[i] * bn_act_grad(act, gam * xh + bet, p0, p1);
      s1 += dz;
      s2 += dz * xh;
    }
  }
  bn_reduce2(scratch, lid, ls, s1, s2);
  if (lid != 0) return;
  red[c] = scratch[0];
  red[C + c] = scratch[ls];
  if (affine) {
    grads[g_off + c] += scratch[ls];
    grads[be_off + c] += scratch[0];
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
  float dz = dy[dy_off + b * dy_bs + c * dy_cs + i] * bn_act_grad(act, gam * xh + bet, p0, p1);
  if (training) {
    float inv_cnt = 1.f / ((float)L * (float)B);
    dz -= (red[c] + xh * red[C + c]) * inv_cnt;
  }
  dx[dx_off + b * dx_bs + c * dx_cs + i] = gam * rstd * dz;
}
