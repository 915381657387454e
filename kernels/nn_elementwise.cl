// nn_elementwise.cl: pointwise neural-network ops on channel-first point features X[c][ld]
// (column j < n valid, the rest padding that kernels never write): bias add and bias gradient,
// activations (softplus, leaky ReLU; ReLU is slope 0) forward and backward, row-block copies
// (concatenation), NeRF positional encoding, softmax over channels.
// 2-D launches: dimension 0 over columns, dimension 1 over channels (rows).

// Activation codes shared with the host (nn/ops.hpp ActKind).
#define ACT_NONE 0
#define ACT_SOFTPLUS 1
#define ACT_LEAKY 2

// Activation value; p0/p1 = (beta, threshold) for softplus, (slope, unused) for leaky ReLU.
// Branch-free exp and log1p for softplus: PoCL's exp/log (precise or native) are scalar calls costing
// ~30 ns per element on the CPU, ten times the GEMM's share; these vectorise. Relative error ~2e-7.
// e^t for t <= 0 (t clamped at -30): Cody-Waite reduction by ln 2, degree-6 Taylor polynomial,
// exponent by bit shift.
inline float nn_exp_neg(float t) {
  t = fmax(t, -30.f);  // below, results are < 1e-13 and denormal arithmetic would stall the CPU
  float k = floor(t * 1.44269504f + 0.5f);
  float r = t - k * 0.693145751953125f - k * 1.428606765330187e-06f;
  float p = 1.f + r * (1.f + r * (0.5f + r * (0.16666667f + r * (0.041666667f + r * (0.0083333333f + r * 0.0013888889f)))));
  return p * as_float(((int)k + 127) << 23);
}
// log(1 + e) for e in [0, 1] via atanh series in s = e / (2 + e) <= 1/3.
inline float nn_log1p_unit(float e) {
  float s = e / (2.f + e), s2 = s * s;
  return 2.f * s * (1.f + s2 * (0.33333333f + s2 * (0.2f + s2 * (0.14285714f + s2 * (0.11111111f + s2 * 0.09090909f)))));
}

// Softplus as max(t, 0) + log(1 + e^-|t|), t = beta x (stable for both signs).
inline float nn_act(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    // Outputs below FLT_MIN are flushed: denormals (softplus of x < -0.83 at beta 100) make every later
    // FMA on the CPU take a microcode assist, ~50x slower GEMMs.
    const float y = bx > p1 ? x : (fmax(bx, 0.f) + nn_log1p_unit(nn_exp_neg(-fabs(bx)))) / p0;
    return fabs(y) < FLT_MIN ? 0.f : y;
  }
  if (kind == ACT_LEAKY) return x > 0.f ? x : p0 * x;
  return x;
}

// Derivative of the activation at pre-activation x.
inline float nn_act_grad(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    if (bx > p1) return 1.f;
    float e = nn_exp_neg(-fabs(bx));  // sigmoid(beta x), stable for both signs
    return bx >= 0.f ? 1.f / (1.f + e) : (e < 1e-30f ? 0.f : e / (1.f + e));  // flushed as above
  }
  if (kind == ACT_LEAKY) return x > 0.f ? 1.f : p0;
  return 1.f;
}

// y[r][j] = x[r][j] + bias[r] for j < n (in place allowed).
__kernel void skirt_nn_bias_add(__global float* y, uint y_off, uint ld, __global const float* bias, uint b_off,
                                uint n, uint rows) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  y[y_off + r * ld + j] += bias[b_off + r];
}

// grad[r] += sum_{j<n} dy[r][j]: one work-group per row, local size LS (power of two, <= 256).
__kernel void skirt_nn_row_sum(__global const float* dy, uint dy_off, uint ld, uint n, __global float* grad,
                               uint g_off, __local float* scratch) {
  uint r = get_group_id(0), lid = get_local_id(0), ls = get_local_size(0);
  __global const float* row = dy + dy_off + (size_t)r * ld;
  float s = 0.f;
  uint chunk = (n + ls - 1) / ls, j0 = min(n, lid * chunk), j1 = min(n, j0 + chunk);  // contiguous per work-item
  for (uint j = j0; j < j1; ++j) s += row[j];
  scratch[lid] = s;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint h = ls / 2; h > 0; h >>= 1) {
    if (lid < h) scratch[lid] += scratch[lid + h];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) grad[g_off + r] += scratch[0];
}

// y = act(x) elementwise over valid columns (x and y may alias).
__kernel void skirt_nn_act_forward(int kind, float p0, float p1, __global const float* x, uint x_off, uint x_ld,
                                   __global float* y, uint y_off, uint y_ld, uint n, uint rows) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  y[y_off + r * y_ld + j] = nn_act(kind, x[x_off + r * x_ld + j], p0, p1);
}

// dx = dy * act'(x) (dx may alias dy); with accumulate != 0, dx += instead.
__kernel void skirt_nn_act_backward(int kind, float p0, float p1, __global const float* x, uint x_off, uint x_ld,
                                    __global const float* dy, uint dy_off, uint dy_ld, __global float* dx,
                                    uint dx_off, uint dx_ld, uint n, uint rows, int accumulate) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  float g = dy[dy_off + r * dy_ld + j] * nn_act_grad(kind, x[x_off + r * x_ld + j], p0, p1);
  uint o = dx_off + r * dx_ld + j;
  dx[o] = accumulate ? dx[o] + g : g;
}

// dst[r][j] (+)= alpha * src[r][j]: copies a block of rows (concatenation and its backward split).
__kernel void skirt_nn_copy_rows(__global const float* src, uint s_off, uint s_ld, __global float* dst, uint d_off,
                                 uint d_ld, uint n, uint rows, int accumulate) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  float v = src[s_off + r * s_ld + j];
  uint o = d_off + r * d_ld + j;
  dst[o] = accumulate ? dst[o] + v : v;
}

// NeRF positional encoding of D input rows with L frequencies 2^k * scale (scale = 1 or pi):
// out rows [x (D), sin(f0 x) (D), cos(f0 x) (D), sin(f1 x), cos(f1 x), ...], D * (1 + 2L) rows.
__kernel void skirt_nn_pe_forward(__global const float* x, uint x_off, uint x_ld, __global float* y, uint y_off,
                                  uint y_ld, uint n, uint d, uint nfreq, float scale) {
  uint j = get_global_id(0), i = get_global_id(1);
  if (j >= n || i >= d) return;
  float v = x[x_off + i * x_ld + j];
  y[y_off + i * y_ld + j] = v;
  float f = scale;
  for (uint k = 0; k < nfreq; ++k) {
    y[y_off + ((1 + 2 * k) * d + i) * y_ld + j] = sin(f * v);
    y[y_off + ((2 + 2 * k) * d + i) * y_ld + j] = cos(f * v);
    f *= 2.f;
  }
}

// Backward of the encoding: dx (+)= dy_x + sum_k f_k (cos(f_k x) dy_sin - sin(f_k x) dy_cos).
__kernel void skirt_nn_pe_backward(__global const float* x, uint x_off, uint x_ld, __global const float* dy,
                                   uint dy_off, uint dy_ld, __global float* dx, uint dx_off, uint dx_ld, uint n,
                                   uint d, uint nfreq, float scale, int accumulate) {
  uint j = get_global_id(0), i = get_global_id(1);
  if (j >= n || i >= d) return;
  float v = x[x_off + i * x_ld + j];
  float g = dy[dy_off + i * dy_ld + j];
  float f = scale;
  for (uint k = 0; k < nfreq; ++k) {
    float gs = dy[dy_off + ((1 + 2 * k) * d + i) * dy_ld + j];
    float gc = dy[dy_off + ((2 + 2 * k) * d + i) * dy_ld + j];
    g += f * (cos(f * v) * gs - sin(f * v) * gc);
    f *= 2.f;
  }
  uint o = dx_off + i * dx_ld + j;
  dx[o] = accumulate ? dx[o] + g : g;
}

// Softmax over the `rows` channels of each valid column (x and y may alias).
__kernel void skirt_nn_softmax_forward(__global const float* x, uint x_off, uint x_ld, __global float* y, uint y_off,
                                       uint y_ld, uint n, uint rows) {
  uint j = get_global_id(0);
  if (j >= n) return;
  float mx = -INFINITY;
  for (uint r = 0; r < rows; ++r) mx = fmax(mx, x[x_off + r * x_ld + j]);
  float s = 0.f;
  for (uint r = 0; r < rows; ++r) {
    float e = exp(x[x_off + r * x_ld + j] - mx);
    y[y_off + r * y_ld + j] = e;
    s += e;
  }
  float inv = 1.f / s;
  for (uint r = 0; r < rows; ++r) y[y_off + r * y_ld + j] *= inv;
}

// Softmax backward from its output y: dx = y * (dy - sum_r dy_r y_r) (dx may alias dy).
__kernel void skirt_nn_softmax_backward(__global const float* y, uint y_off, uint y_ld, __global const float* dy,
                                        uint dy_off, uint dy_ld, __global float* dx, uint dx_off, uint dx_ld, uint n,
                                        uint rows) {
  uint j = get_global_id(0);
  if (j >= n) return;
  float dot = 0.f;
  for (uint r = 0; r < rows; ++r) dot += dy[dy_off + r * dy_ld + j] * y[y_off + r * y_ld + j];
  for (uint r = 0; r < rows; ++r) {
    float yr = y[y_off + r * y_ld + j];
    dx[dx_off + r * dx_ld + j] = yr * (dy[dy_off + r * dy_ld + j] - dot);
  }
}
