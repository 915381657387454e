// util.cl: tiny runtime utilities (buffer fill, block gather, the reduction of split-k GEMM slices).

// x[off + i] = value for i < n; 16 consecutive floats per work-item (float16 and a scalar tail: the
// per-element form ran at a few GB/s on PoCL, and the training step zeroes its 50 MB gradient store).
__kernel void skirt_util_fill(__global float* x, const uint off, const uint n, const float value) {
  const uint i = 16 * get_global_id(0);
  SKIRT_GUARD(i, n);
  if (i + 16 <= n) {
    vstore16((float16)(value), 0, x + off + i);
    return;
  }
  for (uint j = i; j < n; ++j) x[off + j] = value;
}

// dst[dst_off + f*dst_stride + i] = src[src_off + idx[f]*src_stride + i] for i < len: block idx[f] of src
// to block f of dst. Launch (ceil(len / 16), frames); 16 floats per work-item, as skirt_util_fill.
__kernel void skirt_util_gather_blocks(__global const float* src, const uint src_off, const uint src_stride,
                                       __global float* dst, const uint dst_off, const uint dst_stride, const uint len,
                                       __global const int* idx) {
  const uint i = 16 * get_global_id(0), f = get_global_id(1);
  SKIRT_GUARD(i, len);
  __global const float* s = src + src_off + (size_t)idx[f] * src_stride + i;
  __global float* d = dst + dst_off + (size_t)f * dst_stride + i;
  if (i + 16 <= len) {
    vstore16(vload16(0, s), 0, d);
    return;
  }
  for (uint j = 0; i + j < len; ++j) d[j] = s[j];
}

// C(i, j) = alpha * sum_s T_s(i, j) + beta * C(i, j), C column-major at c[c_off + i + j*ldc]: the
// reduction of a GEMM whose inner dimension was split into `slices` partial products, each m x n
// column-major (T_s(i, j) = t[s*m*n + i + j*m]) or, with trans, its transpose (t[s*m*n + j + i*n]).
__kernel void skirt_util_sum_slices(__global const float* t, const uint slices, const uint m, const uint n,
                                    const float alpha, const float beta, __global float* c, const uint c_off,
                                    const uint ldc, const int trans) {
  const uint i = get_global_id(0), j = get_global_id(1);
  if (i >= m || j >= n) return;
  const uint mn = m * n, e = trans ? j + i * n : i + j * m;
  float s = 0.0f;
  for (uint q = 0; q < slices; ++q) s += t[q * mn + e];
  const uint ci = c_off + i + j * ldc;
  c[ci] = beta == 0.0f ? alpha * s : mad(alpha, s, beta * c[ci]);
}
