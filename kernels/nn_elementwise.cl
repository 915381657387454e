// nn_elementwise.cl: pointwise neural-network ops on channel-first point features X[c][ld]
// (column j < n valid, the rest padding that kernels never write): bias add and bias gradient,
// activations (softplus, leaky ReLU; ReLU is slope 0) forward and backward, row-block copies
// (concatenation), NeRF positional encoding, softmax over channels.
// 2-D launches: dimension 0 over columns, dimension 1 over channels (rows).

//@requires nn_activation

// y[r][j] = x[r][j] + bias[r] for j < n (in place allowed).
__kernel void skirt_nn_bias_add(__global float* y, uint y_off, uint ld, __global const float* bias, uint b_off,
                                uint n, uint rows) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  y[y_off + r * ld + j] += bias[b_off + r];
}

// Row sums in two barrier-free passes (PoCL runs local-memory tree reductions slowly):
// skirt_nn_row_partial: work-item (p, r) sums columns [p*chunk, (p+1)*chunk) of row r as float16 with a
// scalar tail; launch (P, rows), local (1, 1); part[r*P + p].
__kernel void skirt_nn_row_partial(__global const float* dy, uint dy_off, uint ld, uint n, uint rows, uint P,
                                   uint chunk, __global float* part) {
  uint p = get_global_id(0), r = get_global_id(1);
  if (p >= P || r >= rows) return;
  __global const float* row = dy + dy_off + (size_t)r * ld;
  uint j0 = min(n, p * chunk), j1 = min(n, j0 + chunk), j = j0;
  float16 v = 0.f;
  for (; j + 16 <= j1; j += 16) v += vload16(0, row + j);
  float s = 0.f;
  for (; j < j1; ++j) s += row[j];
  float8 h = v.lo + v.hi;
  float4 q = h.lo + h.hi;
  part[(size_t)r * P + p] = s + ((q.x + q.y) + (q.z + q.w));
}

// grad[g_off + r] += sum_p part[r*P + p]; launch (rows).
__kernel void skirt_nn_row_finish(__global const float* part, uint rows, uint P, __global float* grad, uint g_off) {
  uint r = get_global_id(0);
  if (r >= rows) return;
  float s = 0.f;
  for (uint p = 0; p < P; ++p) s += part[(size_t)r * P + p];
  grad[g_off + r] += s;
}

// y = act(x) over valid columns, 16 consecutive columns per work-item (float16 and a scalar tail:
// PoCL leaves the per-element form scalar); launch (ceil(n/16), rows). x and y may alias.
__kernel void skirt_nn_act_forward(int kind, float p0, float p1, __global const float* x, uint x_off, uint x_ld,
                                   __global float* y, uint y_off, uint y_ld, uint n, uint rows) {
  uint j = get_global_id(0) * 16, r = get_global_id(1);
  if (j >= n || r >= rows) return;
  __global const float* xp = x + x_off + (size_t)r * x_ld + j;
  __global float* yp = y + y_off + (size_t)r * y_ld + j;
  if (j + 16 <= n) {
    vstore16(nn_act(kind, vload16(0, xp), p0, p1), 0, yp);
  } else {
    for (uint i = 0; i < n - j; ++i) yp[i] = nn_act(kind, xp[i], p0, p1);
  }
}

// dx = dy * act'(x) (dx may alias dy); with accumulate != 0, dx += instead. Same launch as above.
__kernel void skirt_nn_act_backward(int kind, float p0, float p1, __global const float* x, uint x_off, uint x_ld,
                                    __global const float* dy, uint dy_off, uint dy_ld, __global float* dx,
                                    uint dx_off, uint dx_ld, uint n, uint rows, int accumulate) {
  uint j = get_global_id(0) * 16, r = get_global_id(1);
  if (j >= n || r >= rows) return;
  __global const float* xp = x + x_off + (size_t)r * x_ld + j;
  __global const float* gp = dy + dy_off + (size_t)r * dy_ld + j;
  __global float* dp = dx + dx_off + (size_t)r * dx_ld + j;
  if (j + 16 <= n) {
    float16 g = vload16(0, gp) * nn_act_grad(kind, vload16(0, xp), p0, p1);
    vstore16(accumulate ? vload16(0, dp) + g : g, 0, dp);
  } else {
    for (uint i = 0; i < n - j; ++i) {
      float g = gp[i] * nn_act_grad(kind, xp[i], p0, p1);
      dp[i] = accumulate ? dp[i] + g : g;
    }
  }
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

// x[r][j] *= s[j]: every row scaled by a per-point factor (the LBS network's logit freedom).
__kernel void skirt_nn_scale_cols(__global float* x, uint x_off, uint x_ld, __global const float* s, uint s_off,
                                  uint n, uint rows) {
  uint j = get_global_id(0), r = get_global_id(1);
  if (j >= n || r >= rows) return;
  x[x_off + r * x_ld + j] *= s[s_off + j];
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
