// util.cl: tiny runtime utilities (buffer fill, the reduction of split-k GEMM slices).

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
