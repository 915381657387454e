// nn_im2col.cl: the layout moves that turn the UNet's convolutions into GEMMs (lib/nn/conv.cpp).
// A conv maps an input map (C channels, H x W) to an output (Ho x Wo); with P = B*Ho*Wo output pixels
// of a batch merged into one axis and ld >= P (padded for the GEMM, pad columns are written as 0):
//   col[(c*KS + ky)*KS + kx][b*Ho*Wo + oy*Wo + ox] = x[b][c][oy*S-P+ky][ox*S-P+kx]  (0 outside)
//   rows[c][b*HW + i] = map[b][c][i]
// col2im is the adjoint of im2col (a gather over the taps that read each input pixel, so no atomics).
// Maps are views: element (b, c, i) at off + b*bs + c*hw + i.
// The conv geometry is compiled in (-DKS=<kernel size> -DST=<stride> -DPD=<padding>), so the tap
// arithmetic has constant divisors and unrolled loops.
// float16 with 4-byte alignment: one unaligned 512-bit load or store where the target has them.
typedef float float16u __attribute__((ext_vector_type(16), aligned(4)));

#ifndef KS
#define KS 1
#define ST 1
#define PD 0
#endif

// col [C*KS*KS][ld] from x for columns < B*Ho*Wo; launch (C*KS*KS, B), local (1, 1): each work-item one
// col row of one frame, row by row with the border columns split off, so the inner loop is a plain
// (for ST = 1, contiguous) copy LLVM vectorises. One work-item per output row (and, before that, per
// element) paid PoCL's per-work-item cost on 128-float rows. Pad columns: skirt_nn_im2col_pad.
__kernel void skirt_nn_im2col(__global const float* x, uint x_off, uint x_bs, uint hi, uint wi, uint ho, uint wo,
                              uint B, __global float* col, uint ld) {
  uint r = get_global_id(0), b = get_global_id(1);
  if (b >= B) return;
  int c = r / (KS * KS), t = r - c * (KS * KS), ky = t / KS, kx = t - ky * KS;
  // Output columns ox whose input column ox*ST - PD + kx lies in [0, wi): [lo, hi1).
  const int lo = min((int)wo, PD - kx > 0 ? (PD - kx + ST - 1) / ST : 0);
  const int last = (int)wi - 1 + PD - kx;
  const int hi1 = max(lo, min((int)wo, last < 0 ? 0 : last / ST + 1));
  __global float* cp = col + (size_t)r * ld + (size_t)b * ho * wo;
  __global const float* xc = x + x_off + (size_t)b * x_bs + (size_t)c * hi * wi + kx - PD;
  for (uint oy = 0; oy < ho; ++oy, cp += wo) {
    const int iy = (int)oy * ST - PD + ky;
    if (iy < 0 || iy >= (int)hi) {
      uint ox = 0;
      for (; ox + 16 <= wo; ox += 16) *(__global float16u*)(cp + ox) = (float16)(0.f);
      for (; ox < wo; ++ox) cp[ox] = 0.f;
      continue;
    }
    __global const float* xr = xc + (size_t)iy * wi;
    for (int ox = 0; ox < lo; ++ox) cp[ox] = 0.f;
#if ST == 1
    int ox = lo;
    for (; ox + 16 <= hi1; ox += 16) *(__global float16u*)(cp + ox) = *(__global const float16u*)(xr + ox);
    for (; ox < hi1; ++ox) cp[ox] = xr[ox];
#else
    for (int ox = lo; ox < hi1; ++ox) cp[ox] = xr[ox * ST];
#endif
    for (int ox = hi1; ox < (int)wo; ++ox) cp[ox] = 0.f;
  }
}

// Zeros col columns [P, ld) of every row; launch (ld - P, rows).
__kernel void skirt_nn_im2col_pad(__global float* col, uint P, uint ld) {
  uint p = P + get_global_id(0), r = get_global_id(1);
  if (p >= ld) return;
  col[(size_t)r * ld + p] = 0.f;
}

// dx[b][c][iy][ix] (+)= sum of the col entries that im2col read from it (+ bias[c] when given);
// launch (Wi, Hi, C), each work-item one input pixel of channel c for every frame.
__kernel void skirt_nn_col2im(__global const float* col, uint ld, uint ho, uint wo, __global float* dx, uint dx_off,
                              uint dx_bs, uint C, uint hi, uint wi, uint B, int accumulate, __global const float* bias,
                              uint b_off, int with_bias) {
  uint ix = get_global_id(0), iy = get_global_id(1), c = get_global_id(2);
  if (ix >= wi || iy >= hi || c >= C) return;
  __global const float* cc = col + (size_t)c * KS * KS * ld;
  const float b0 = with_bias ? bias[b_off + c] : 0.f;
  const uint hwo = ho * wo;
  for (uint b = 0; b < B; ++b) {
    __global const float* cb = cc + (size_t)b * hwo;
    float acc = b0;
#pragma unroll
    for (int ky = 0; ky < KS; ++ky) {
      int ty = (int)iy + PD - ky;
      if (ty < 0 || ty % ST != 0 || ty / ST >= (int)ho) continue;
      int oy = ty / ST;
#pragma unroll
      for (int kx = 0; kx < KS; ++kx) {
        int tx = (int)ix + PD - kx;
        if (tx < 0 || tx % ST != 0 || tx / ST >= (int)wo) continue;
        acc += cb[(size_t)(ky * KS + kx) * ld + oy * wo + tx / ST];
      }
    }
    size_t xi = dx_off + (size_t)b * dx_bs + ((size_t)c * hi + iy) * wi + ix;
    dx[xi] = accumulate ? dx[xi] + acc : acc;
  }
}

// rows[c][b*hw + i] = map[b][c][i], zero for columns >= B*hw; launch (B + 1, C), local (1, 1): work-item
// (b, c) copies one contiguous plane, b = B zeroes the pad columns (per-element work-items with a
// division each ran this layout move at a fraction of the memory rate).
__kernel void skirt_nn_map_to_rows(__global const float* m, uint m_off, uint m_bs, uint hw, uint B,
                                   __global float* rows, uint ld) {
  uint b = get_global_id(0), c = get_global_id(1);
  if (b > B) return;
  __global float* r = rows + (size_t)c * ld;
  if (b == B) {
    for (uint p = B * hw; p < ld; ++p) r[p] = 0.f;
    return;
  }
  __global const float* src = m + m_off + (size_t)b * m_bs + (size_t)c * hw;
  r += (size_t)b * hw;
  uint i = 0;
  for (; i + 16 <= hw; i += 16) *(__global float16u*)(r + i) = *(__global const float16u*)(src + i);
  for (; i < hw; ++i) r[i] = src[i];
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

// Tap-flipped transpose of a weight-shaped tensor: dst[j][i][T-1-t] (+)= src[i][j][t], src [R][S][T]
// row-major (T = KS*KS taps). It turns a stride-1 conv's weight [co][ci][t] into the weight of its
// data-gradient conv [ci][co][t'] (that conv runs over dy with the kernel flipped), and that conv's
// weight gradient back into the layer's. Launch (T, S, R).
__kernel void skirt_nn_flip_weights(__global const float* src, uint s_off, uint R, uint S, __global float* dst,
                                    uint d_off, int accumulate) {
  uint t = get_global_id(0), j = get_global_id(1), i = get_global_id(2);
  if (t >= KS * KS || j >= S || i >= R) return;
  const float v = src[s_off + ((size_t)i * S + j) * (KS * KS) + t];
  const size_t di = d_off + ((size_t)j * R + i) * (KS * KS) + (KS * KS - 1 - t);
  dst[di] = accumulate ? dst[di] + v : v;
}

// map[b][c][i] = bias[c] (the start of a GEMM that adds the product with beta = 1); launch (hw, C, B).
__kernel void skirt_nn_map_fill_bias(__global float* m, uint m_off, uint m_bs, uint hw, uint C, uint B,
                                     __global const float* bias, uint b_off) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= hw || c >= C || b >= B) return;
  m[m_off + (size_t)b * m_bs + (size_t)c * hw + i] = bias[b_off + c];
}
