// nn_im2col.cl: the layout moves that turn the UNet's convolutions into GEMMs (lib/nn/conv.cpp).
// A conv maps an input map (C channels, H x W) to an output (Ho x Wo); with P = B*Ho*Wo output pixels
// of a batch merged into one axis and ld >= P (padded for the GEMM, pad columns are written as 0):
//   col[(c*KS + ky)*KS + kx][b*Ho*Wo + oy*Wo + ox] = x[b][c][oy*S-P+ky][ox*S-P+kx]  (0 outside)
//   rows[c][b*HW + i] = map[b][c][i]
// col2im is the adjoint of im2col (a gather over the taps that read each input pixel, so no atomics).
// Maps are views: element (b, c, i) at off + b*bs + c*hw + i.

// col [C*KS*KS][ld] from x for columns < B*Ho*Wo; launch (Wo, Ho, C*KS*KS), each work-item one
// (ox, oy, row) for every frame (no per-element integer division; dimension 0 runs along contiguous
// output columns, which PoCL vectorises). Pad columns: skirt_nn_im2col_pad.
__kernel void skirt_nn_im2col(__global const float* x, uint x_off, uint x_bs, uint hi, uint wi, uint ho, uint wo,
                              uint B, int ks, int st, int pd, __global float* col, uint ld) {
  uint ox = get_global_id(0), oy = get_global_id(1), r = get_global_id(2);
  if (ox >= wo || oy >= ho) return;
  int kk = ks * ks, c = r / kk, t = r - c * kk, ky = t / ks, kx = t - ky * ks;
  int iy = (int)oy * st - pd + ky, ix = (int)ox * st - pd + kx;
  bool inside = iy >= 0 && iy < (int)hi && ix >= 0 && ix < (int)wi;
  __global const float* xp = x + x_off + ((size_t)c * hi + (inside ? iy : 0)) * wi + (inside ? ix : 0);
  __global float* cp = col + (size_t)r * ld + oy * wo + ox;
  uint hwo = ho * wo;
  for (uint b = 0; b < B; ++b) cp[(size_t)b * hwo] = inside ? xp[(size_t)b * x_bs] : 0.f;
}

// Zeros col columns [P, ld) of every row; launch (ld - P, rows).
__kernel void skirt_nn_im2col_pad(__global float* col, uint P, uint ld) {
  uint p = P + get_global_id(0), r = get_global_id(1);
  if (p >= ld) return;
  col[(size_t)r * ld + p] = 0.f;
}

// dx[b][c][iy][ix] (+)= sum of the col entries that im2col read from it (+ bias[c] when given);
// launch (Hi*Wi, C, B).
__kernel void skirt_nn_col2im(__global const float* col, uint ld, uint ho, uint wo, __global float* dx, uint dx_off,
                              uint dx_bs, uint C, uint hi, uint wi, uint B, int ks, int st, int pd, int accumulate,
                              __global const float* bias, uint b_off, int with_bias) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= hi * wi || c >= C || b >= B) return;
  int iy = i / wi, ix = i - iy * wi;
  __global const float* cb = col + (size_t)c * ks * ks * ld + (size_t)b * ho * wo;
  float acc = with_bias ? bias[b_off + c] : 0.f;
  for (int ky = 0; ky < ks; ++ky) {
    int ty = iy + pd - ky;
    if (ty < 0 || ty % st != 0) continue;
    int oy = ty / st;
    if (oy >= (int)ho) continue;
    for (int kx = 0; kx < ks; ++kx) {
      int tx = ix + pd - kx;
      if (tx < 0 || tx % st != 0) continue;
      int ox = tx / st;
      if (ox >= (int)wo) continue;
      acc += cb[(size_t)(ky * ks + kx) * ld + oy * wo + ox];
    }
  }
  size_t xi = dx_off + (size_t)b * dx_bs + (size_t)c * hi * wi + i;
  dx[xi] = accumulate ? dx[xi] + acc : acc;
}

// rows[c][b*hw + i] = map[b][c][i], zero for columns >= B*hw; launch (ld, C).
__kernel void skirt_nn_map_to_rows(__global const float* m, uint m_off, uint m_bs, uint hw, uint B,
                                   __global float* rows, uint ld) {
  uint p = get_global_id(0), c = get_global_id(1);
  if (p >= ld) return;
  float v = 0.f;
  if (p < B * hw) {
    uint b = p / hw;
    v = m[m_off + (size_t)b * m_bs + (size_t)c * hw + (p - b * hw)];
  }
  rows[(size_t)c * ld + p] = v;
}

// map[b][c][i] = (accumulate ? map : 0) + rows[c][b*hw + i] (+ bias[c] when given); launch (hw, C, B).
__kernel void skirt_nn_rows_to_map(__global const float* rows, uint ld, __global float* m, uint m_off, uint m_bs,
                                   uint hw, uint C, uint B, int accumulate, __global const float* bias, uint b_off,
                                   int with_bias) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= hw || c >= C || b >= B) return;
  float v = rows[(size_t)c * ld + (size_t)b * hw + i] + (with_bias ? bias[b_off + c] : 0.f);
  size_t mi = m_off + (size_t)b * m_bs + (size_t)c * hw + i;
  m[mi] = accumulate ? m[mi] + v : v;
}
