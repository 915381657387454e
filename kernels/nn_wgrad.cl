// nn_wgrad.cl: helpers for the weight gradient dW[k][n] = sum_m X[k][m] dY[n][m] of a 1x1 conv,
// whose reduction runs along the contiguous point axis of both operands (a layout CLBlast can only
// handle through its slow pad/transpose kernels):
// - a tiled transpose [rows][ld] -> [ld][rows_pad] (rows >= `rows` written as zeros), after which
//   the GEMM runs in its fast form;
// - a direct kernel for narrow layers (out <= 16, e.g. the 256 -> 3 output heads).

#define TT 16
#ifndef OUT
#define OUT 16  // output count of skirt_nn_wgrad_narrow; the host passes -DOUT=<out>
#endif

// dst[j][r] = src[r][j] for j < cols_pad, r < rows_pad, zero where j >= cols or r >= rows;
// launch (cols_pad, rows_pad), local (16, 16).
__kernel void skirt_nn_transpose(__global const float* src, uint s_off, uint s_ld, uint rows, uint cols,
                                 __global float* dst, uint rows_pad, uint cols_pad) {
  __local float tile[TT][TT + 1];
  uint lx = get_local_id(0), ly = get_local_id(1);
  uint j0 = get_group_id(0) * TT, r0 = get_group_id(1) * TT;
  uint j = j0 + lx, r = r0 + ly;
  tile[ly][lx] = (j < cols && r < rows) ? src[s_off + r * s_ld + j] : 0.f;
  barrier(CLK_LOCAL_MEM_FENCE);
  uint oj = j0 + ly, orr = r0 + lx;
  if (oj < cols_pad && orr < rows_pad) dst[(size_t)oj * rows_pad + orr] = tile[lx][ly];
}

// dw[k * OUT + o] += sum_m x[k][m] dy[o][m] for OUT (define) outputs; one work-group per input row k.
__kernel void skirt_nn_wgrad_narrow(__global const float* x, uint x_off, uint x_ld, __global const float* dy,
                                    uint dy_off, uint dy_ld, uint m, __global float* dw, uint dw_off,
                                    __local float* scratch) {
  uint k = get_group_id(0), lid = get_local_id(0), ls = get_local_size(0);
  float acc[OUT];
  for (int o = 0; o < OUT; ++o) acc[o] = 0.f;
  __global const float* xr = x + x_off + (size_t)k * x_ld;
  uint chunk = (m + ls - 1) / ls, j0 = min(m, lid * chunk), j1 = min(m, j0 + chunk);  // contiguous per work-item
  for (uint j = j0; j < j1; ++j) {
    float xv = xr[j];
    for (int o = 0; o < OUT; ++o) acc[o] += xv * dy[dy_off + o * dy_ld + j];
  }
  for (int o = 0; o < OUT; ++o) {
    scratch[lid] = acc[o];
    barrier(CLK_LOCAL_MEM_FENCE);
    for (uint h = ls / 2; h > 0; h >>= 1) {
      if (lid < h) scratch[lid] += scratch[lid + h];
      barrier(CLK_LOCAL_MEM_FENCE);
    }
    if (lid == 0) dw[dw_off + k * OUT + o] += scratch[0];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
}

// y[i] += sum_s x[s * stride + i], i < n (sums split-reduction partial products).
__kernel void skirt_nn_sum_slices(__global const float* x, uint slices, uint stride, __global float* y, uint y_off,
                                  uint n) {
  uint i = get_global_id(0);
  if (i >= n) return;
  float s = 0.f;
  for (uint k = 0; k < slices; ++k) s += x[k * stride + i];
  y[y_off + i] += s;
}

// Register-blocked weight gradient on the original layouts (no transposes): each work-item owns a
// 4 (k) x 4 (n) block and one chunk of the point axis, reduced 8 points at a time;
// part[s][k][n] = sum over chunk s of x[k][m] dy[n][m]. Launch (N/4, K/4, S). Assumes K, N multiples
// of 4 and chunk, m multiples of 8 (ld is a multiple of 128). Partial sums go through skirt_nn_sum_slices.
__kernel void skirt_nn_wgrad_blocked(__global const float* x, uint x_off, uint x_ld, __global const float* dy,
                                     uint dy_off, uint dy_ld, uint chunk, uint m, uint K, uint N,
                                     __global float* part) {
  uint nb = get_global_id(0), kb = get_global_id(1), s = get_global_id(2);
  if (nb * 4 >= N || kb * 4 >= K) return;
  uint m0 = s * chunk, m1 = min(m0 + chunk, m);
  __global const float* x0p = x + x_off + (size_t)(kb * 4) * x_ld;
  __global const float* d0p = dy + dy_off + (size_t)(nb * 4) * dy_ld;
  float8 a00 = 0, a01 = 0, a02 = 0, a03 = 0, a10 = 0, a11 = 0, a12 = 0, a13 = 0;
  float8 a20 = 0, a21 = 0, a22 = 0, a23 = 0, a30 = 0, a31 = 0, a32 = 0, a33 = 0;
  for (uint j = m0; j < m1; j += 8) {
    float8 x0 = vload8(0, x0p + j), x1 = vload8(0, x0p + x_ld + j);
    float8 x2 = vload8(0, x0p + 2 * x_ld + j), x3 = vload8(0, x0p + 3 * x_ld + j);
    float8 d0 = vload8(0, d0p + j), d1 = vload8(0, d0p + dy_ld + j);
    float8 d2 = vload8(0, d0p + 2 * dy_ld + j), d3 = vload8(0, d0p + 3 * dy_ld + j);
    a00 = mad(x0, d0, a00); a01 = mad(x0, d1, a01); a02 = mad(x0, d2, a02); a03 = mad(x0, d3, a03);
    a10 = mad(x1, d0, a10); a11 = mad(x1, d1, a11); a12 = mad(x1, d2, a12); a13 = mad(x1, d3, a13);
    a20 = mad(x2, d0, a20); a21 = mad(x2, d1, a21); a22 = mad(x2, d2, a22); a23 = mad(x2, d3, a23);
    a30 = mad(x3, d0, a30); a31 = mad(x3, d1, a31); a32 = mad(x3, d2, a32); a33 = mad(x3, d3, a33);
  }
  __global float* p = part + ((size_t)s * K + kb * 4) * N + nb * 4;
#define HSUM(v) (((v).s0 + (v).s1) + ((v).s2 + (v).s3) + ((v).s4 + (v).s5) + ((v).s6 + (v).s7))
  p[0] = HSUM(a00); p[1] = HSUM(a01); p[2] = HSUM(a02); p[3] = HSUM(a03);
  p += N;
  p[0] = HSUM(a10); p[1] = HSUM(a11); p[2] = HSUM(a12); p[3] = HSUM(a13);
  p += N;
  p[0] = HSUM(a20); p[1] = HSUM(a21); p[2] = HSUM(a22); p[3] = HSUM(a23);
  p += N;
  p[0] = HSUM(a30); p[1] = HSUM(a31); p[2] = HSUM(a32); p[3] = HSUM(a33);
#undef HSUM
}
