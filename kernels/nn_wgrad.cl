// nn_wgrad.cl: helpers of nn::outer_accumulate (lib/nn/wgrad.hpp), the weight gradients
// G[k][n] += sum_m X[k][m] dY[n][m], whose reduction runs along the contiguous point axis of both
// operands (a layout CLBlast can only handle through its slow pad/transpose kernels):
// - a tiled transpose [rows][ld] -> [ld][rows_pad] (rows >= `rows` written as zeros), after which
//   the GEMM runs in its fast form, and the add of its padded result into the gradient;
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

// g[g_off + i*cols + j] += t[i*ld + j] for i < rows, j < cols (a padded product added into a gradient);
// launch (cols, rows).
__kernel void skirt_nn_add_block(__global const float* t, uint ld, uint rows, uint cols, __global float* g,
                                 uint g_off) {
  uint j = get_global_id(0), i = get_global_id(1);
  if (j >= cols || i >= rows) return;
  g[g_off + (size_t)i * cols + j] += t[(size_t)i * ld + j];
}

