// nn_wgrad.cl: helpers of nn::outer_accumulate (lib/nn/wgrad.hpp), the weight gradients
// G[k][n] += sum_m X[k][m] dY[n][m], whose reduction runs along the contiguous point axis of both
// operands (a layout CLBlast can only handle through its slow pad/transpose kernels):
// - a tiled transpose [rows][ld] -> [ld][rows_pad] (rows >= `rows` written as zeros), after which
//   the GEMM runs in its fast form, and the add of its padded result into the gradient;
// - direct two-pass kernels for narrow layers (out <= 16, e.g. the 256 -> 3 output heads).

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

// Narrow layers in two barrier-free passes: skirt_nn_wgrad_narrow_partial, work-item (p, k), sums
// x[k][m] dy[o][m] over chunk p of the points for the OUT (define) outputs as float16 accumulators;
// launch (P, K), local (1, 1); part[(k*P + p)*OUT + o].
__kernel void skirt_nn_wgrad_narrow_partial(__global const float* x, uint x_off, uint x_ld, __global const float* dy,
                                            uint dy_off, uint dy_ld, uint m, uint K, uint P, uint chunk,
                                            __global float* part) {
  uint p = get_global_id(0), k = get_global_id(1);
  if (p >= P || k >= K) return;
  __global const float* xr = x + x_off + (size_t)k * x_ld;
  __global const float* g = dy + dy_off;
  uint j0 = min(m, p * chunk), j1 = min(m, j0 + chunk), j = j0;
  float16 acc[OUT];
  for (int o = 0; o < OUT; ++o) acc[o] = 0.f;
  for (; j + 16 <= j1; j += 16) {
    float16 xv = vload16(0, xr + j);
    for (int o = 0; o < OUT; ++o) acc[o] = mad(xv, vload16(0, g + (size_t)o * dy_ld + j), acc[o]);
  }
  float tail[OUT];
  for (int o = 0; o < OUT; ++o) tail[o] = 0.f;
  for (; j < j1; ++j)
    for (int o = 0; o < OUT; ++o) tail[o] = mad(xr[j], g[(size_t)o * dy_ld + j], tail[o]);
  for (int o = 0; o < OUT; ++o) {
    float8 h = acc[o].lo + acc[o].hi;
    float4 q = h.lo + h.hi;
    part[((size_t)k * P + p) * OUT + o] = tail[o] + ((q.x + q.y) + (q.z + q.w));
  }
}

// dw[dw_off + k*OUT + o] += sum_p part[(k*P + p)*OUT + o]; launch (K*OUT).
__kernel void skirt_nn_wgrad_narrow_finish(__global const float* part, uint K, uint P, __global float* dw,
                                           uint dw_off) {
  uint i = get_global_id(0);
  if (i >= K * OUT) return;
  uint k = i / OUT, o = i - k * OUT;
  float s = 0.f;
  for (uint p = 0; p < P; ++p) s += part[((size_t)k * P + p) * OUT + o];
  dw[dw_off + i] += s;
}

// g[g_off + i*cols + j] += t[i*ld + j] for i < rows, j < cols (a padded product added into a gradient);
// launch (cols, rows).
__kernel void skirt_nn_add_block(__global const float* t, uint ld, uint rows, uint cols, __global float* g,
                                 uint g_off) {
  uint j = get_global_id(0), i = get_global_id(1);
  if (j >= cols || i >= rows) return;
  g[g_off + (size_t)i * cols + j] += t[(size_t)i * ld + j];
}

