// gemm_skinny.cl: column-major GEMM for skinny shapes that CLBlast runs at ~2 GFLOP/s on PoCL:
// few output columns (n <= SK_MAX, e.g. the 256 -> 3 heads) or a short inner dimension (k <= SK_MAX,
// their backward). One work-item per row i of C; rows are contiguous in memory (op(A) = A), so a
// work-group reads A and writes C coalesced, and B is a uniform (broadcast) read.
//   C(i,j) = alpha * sum_l A(i,l) * op(B)(l,j) + beta * C(i,j),  C(i,j) at c[c_off + i + j*ldc]
// Defines: SK_N (small_n: the exact n) or SK_K (small_k: the exact k); TRANS_B (op(B) = B^T).
// beta == 0 never reads C, so C may hold garbage (BLAS semantics).

#ifdef TRANS_B
#define B_AT(l, j) b[b_off + (j) + (l)*ldb]
#else
#define B_AT(l, j) b[b_off + (l) + (j)*ldb]
#endif

// The arguments of every kernel here: m rows of C, the free dimension `dim` (k or n), then A, B and C,
// each with an offset, leading dimension and batch stride (dimension 1 of the launch is the batch).
#define SK_ARGS(dim)                                                                                                   \
  const uint m, const uint dim, const float alpha, __global const float *a, uint a_off, const uint lda,                \
      const uint a_stride, __global const float *b, uint b_off, const uint ldb, const uint b_stride, const float beta, \
      __global float *c, uint c_off, const uint ldc, const uint c_stride
// Moves the offsets to this work-item's batch.
#define SK_BATCH_OFFSETS()             \
  const uint batch = get_global_id(1); \
  a_off += batch * a_stride;           \
  b_off += batch * b_stride;           \
  c_off += batch * c_stride

#ifdef SK_N
// n == SK_N output columns, any k. Dimension 1 is the batch index.
__kernel void skirt_gemm_small_n(SK_ARGS(k)) {
  const uint i = get_global_id(0);
  SKIRT_GUARD(i, m);
  SK_BATCH_OFFSETS();
  float acc[SK_N];
  for (uint j = 0; j < SK_N; ++j) acc[j] = 0.0f;
  for (uint l = 0; l < k; ++l) {
    const float av = a[a_off + i + l * lda];
    for (uint j = 0; j < SK_N; ++j) acc[j] = mad(av, B_AT(l, j), acc[j]);
  }
  for (uint j = 0; j < SK_N; ++j) {
    const uint ci = c_off + i + j * ldc;
    c[ci] = beta == 0.0f ? alpha * acc[j] : mad(alpha, acc[j], beta * c[ci]);
  }
}
#endif

#ifdef SK_N
// The same with 4 consecutive rows per work-item as float4 (requires m, lda, ldc, a_off, c_off and
// the batch strides to be multiples of 4): explicit vectors, since PoCL does not vectorise the
// accumulator loop of the scalar version across work-items.
__kernel void skirt_gemm_small_n4(SK_ARGS(k)) {
  const uint i4 = get_global_id(0);
  if (4 * i4 >= m) return;
  SK_BATCH_OFFSETS();
  float4 acc[SK_N];
  for (uint j = 0; j < SK_N; ++j) acc[j] = (float4)(0.0f);
  __global const float* ap = a + a_off + 4 * i4;
  for (uint l = 0; l < k; ++l) {
    const float4 av = vload4(0, ap + l * lda);
    for (uint j = 0; j < SK_N; ++j) acc[j] = mad(av, (float4)(B_AT(l, j)), acc[j]);
  }
  for (uint j = 0; j < SK_N; ++j) {
    __global float* cp = c + c_off + 4 * i4 + j * ldc;
    const float4 r = beta == 0.0f ? alpha * acc[j] : mad((float4)(alpha), acc[j], beta * vload4(0, cp));
    vstore4(r, 0, cp);
  }
}
#endif

#ifdef SK_K
// k == SK_K inner dimension, any n.
__kernel void skirt_gemm_small_k(SK_ARGS(n)) {
  const uint i = get_global_id(0);
  SKIRT_GUARD(i, m);
  SK_BATCH_OFFSETS();
  float av[SK_K];
  for (uint l = 0; l < SK_K; ++l) av[l] = a[a_off + i + l * lda];
  for (uint j = 0; j < n; ++j) {
    float s = 0.0f;
    for (uint l = 0; l < SK_K; ++l) s = mad(av[l], B_AT(l, j), s);
    const uint ci = c_off + i + j * ldc;
    c[ci] = beta == 0.0f ? alpha * s : mad(alpha, s, beta * c[ci]);
  }
}
#endif
