// gemm_cpu.cl: column-major SGEMM for CPU OpenCL devices (PoCL), C = alpha * A * op(B) + beta * C with
// A = m x k not transposed, in the BLIS way: op(B) and A are packed into NR-column and MR-row panels,
// and a micro-kernel computes one MR x NR tile of C: MR = 16*MV rows as float16 vectors times NR
// columns as broadcast scalars, MV*NR accumulators held in registers while k streams (the host shapes the
// tile to the registers: 32 x 12 or 48 x 8 in zmm with AVX-512, 16 x 6 in pairs of ymm with AVX2).
// Every work-group is one work-item (local size 1), so PoCL neither loops nor vectorises across
// work-items. Packing matters: unpacked, the power-of-two strides of A and B (lda, ldb) map the panels
// onto a few L1 sets and the micro-kernel ran at a third of its speed.
//   C(i,j) at c[c_off + i + j*ldc], A(i,l) at a[a_off + i + l*lda],
//   op(B)(l,j) at b[b_off + j + l*ldb] with TRANS_B (B is n x k), else b[b_off + l + j*ldb].
// Two drivers over the same micro-kernel:
// - skirt_gemm_cpu_pack_b + skirt_gemm_cpu: large m (point MLPs, convolutions). op(B) is packed once
//   into a global buffer; each work-item takes `rows` rows of C, tile by tile over all k (the tile's
//   C stays in cache between k blocks) and packs each A block into local memory, prefetching the next.
// - skirt_gemm_cpu_kouter: small m with long k (weight gradients). Work-item (t, z) takes rows of C and
//   the k slice z; per k block it packs op(B) and A into local memory and updates every tile.
// The grid's last dimension is the batch index (or the k slice); any m, n, k: tiles past m or n are
// zero-padded in the packs and not stored. beta == 0 never reads C (BLAS semantics).
// Defines: MV, NR, KC (k block), TRANS_B, TRANS_A (op(A) = A^T; skirt_gemm_cpu_kouter only).

#ifndef MV
#define MV 2
#endif
#ifndef NR
#define NR 12
#endif
#ifndef KC
#define KC 256
#endif
#define MR (16 * MV)

// __builtin_prefetch is a clang builtin, not OpenCL C: compilers that go through SPIR-V (Mesa's Rusticl)
// cannot translate llvm.prefetch (Mesa 22.3's translator then exits the host process), so it is used
// only on native targets such as PoCL's.
#if defined(__SPIR__) || defined(__SPIR64__) || defined(__SPIRV__)
#define SKIRT_GEMM_PREFETCH(p) ((void)0)
#else
#define SKIRT_GEMM_PREFETCH(p) __builtin_prefetch(p)
#endif

// float16 with 4-byte alignment: one unaligned 512-bit load/store (PoCL's vstore16 splits into three).
typedef float float16u __attribute__((ext_vector_type(16), aligned(4)));
typedef float float4u __attribute__((ext_vector_type(4), aligned(4)));
#define LOAD16(p) (*(__global const float16u*)(p))
#define STORE16(p, v) (*(__global float16u*)(p) = (v))
#define LSTORE16(p, v) (*(__local float16u*)(p) = (v))

#ifdef TRANS_B
#define B_AT(l, j) b[(size_t)(l)*ldb + (j)]
#else
#define B_AT(l, j) b[(l) + (size_t)(j)*ldb]
#endif

// C tile update for the MR x NR tile at cp = &C(i0, j0), of which mv rows and nv columns exist.
// `first`: the first k block, which applies beta; later blocks add to C. bias (or 0): bias[j] added to
// column j (pass it with the first block only).
__attribute__((always_inline)) inline void skirt_gemm_cpu_store(float16 acc[MV][NR], __global float* cp, const uint ldc,
                                                                const float alpha, const float beta, const int first,
                                                                const uint mv, const uint nv,
                                                                __global const float* bias) {
  if (mv == MR) {
#pragma unroll
    for (int j = 0; j < NR; ++j) {
      if (j < nv) {
#pragma unroll
        for (int v = 0; v < MV; ++v) {
          __global float* p = cp + v * 16 + (size_t)j * ldc;
          float16 r = alpha * acc[v][j];
          if (bias) r += bias[j];
          if (!first)
            r += LOAD16(p);
          else if (beta != 0.0f)
            r = fma((float16)(beta), LOAD16(p), r);
          STORE16(p, r);
        }
      }
    }
  } else {
    float t[MR];
    for (int j = 0; j < NR; ++j) {
      if (j >= nv) break;
#pragma unroll
      for (int v = 0; v < MV; ++v) vstore16(acc[v][j], v, t);
      for (uint i = 0; i < mv; ++i) {
        __global float* p = cp + i + (size_t)j * ldc;
        float r = alpha * t[i];
        if (bias) r += bias[j];
        if (!first)
          r += *p;
        else if (beta != 0.0f)
          r = fma(beta, *p, r);
        *p = r;
      }
    }
  }
}

// The micro-kernel: ap = packed A (kc steps of MR floats), bp = packed B (kc steps of NR floats). With
// PF, step l also prefetches pf[l * pf_ld] (a line of the next A block).
#define SKIRT_GEMM_CPU_TILE(NAME, BSPACE, PF)                                                                 \
  __attribute__((always_inline)) inline void NAME(                                                            \
      __local const float* restrict ap, BSPACE const float* restrict bp, const uint kc, __global float* cp,   \
      const uint ldc, const float alpha, const float beta, const int first, const uint mv, const uint nv,     \
      __global const float* pf, const uint pf_ld, __global const float* bias) {                               \
    float16 acc[MV][NR];                                                                                      \
    _Pragma("unroll") for (int j = 0; j < NR; ++j) _Pragma("unroll") for (int v = 0; v < MV; ++v) acc[v][j] = \
        (float16)(0.0f);                                                                                      \
    for (uint l = 0; l < kc; ++l) {                                                                           \
      if (PF) SKIRT_GEMM_PREFETCH(pf + (size_t)l * pf_ld);                                                    \
      float16 av[MV];                                                                                         \
      _Pragma("unroll") for (int v = 0; v < MV; ++v) av[v] = vload16(v, ap);                                  \
      _Pragma("unroll") for (int j = 0; j < NR; ++j) {                                                        \
        const float16 bv = (float16)(bp[j]);                                                                  \
        _Pragma("unroll") for (int v = 0; v < MV; ++v) acc[v][j] = fma(av[v], bv, acc[v][j]);                 \
      }                                                                                                       \
      ap += MR;                                                                                               \
      bp += NR;                                                                                               \
    }                                                                                                         \
    skirt_gemm_cpu_store(acc, cp, ldc, alpha, beta, first, mv, nv, bias);                                     \
  }

SKIRT_GEMM_CPU_TILE(skirt_gemm_cpu_tile_g, __global, 0)
SKIRT_GEMM_CPU_TILE(skirt_gemm_cpu_tile_gpf, __global, 1)
SKIRT_GEMM_CPU_TILE(skirt_gemm_cpu_tile_l, __local, 0)
SKIRT_GEMM_CPU_TILE(skirt_gemm_cpu_tile_lpf, __local, 1)

// Element (i, l) of A: column-major, or with TRANS_A (kouter only) the transpose of a column-major
// k x m matrix, i.e. rows of A contiguous along l (the channel-first operands of weight gradients).
#ifdef TRANS_A
#define A_OFF(i, l) ((size_t)(i)*lda + (l))
#else
#define A_OFF(i, l) ((i) + (size_t)(l)*lda)
#endif

// Packs A[i0:i0+MR, kb:kb+kc] (as = &A(i0, kb)) into dst as kc x MR; rows from mv on are zeros.
__attribute__((always_inline)) inline void skirt_gemm_cpu_pack_a(__global const float* as, const uint lda,
                                                                 const uint kc, const uint mv, __local float* dst) {
#ifdef TRANS_A
  // Rows of A^T are contiguous along l: 4 x 4 blocks as four float4 loads transposed in registers into
  // four float4 stores (scalar copies cost the weight gradients a quarter of their time).
  const uint mv4 = mv / 4 * 4, kc4 = kc / 4 * 4;
  for (uint i = 0; i < mv4; i += 4) {
    __global const float* r0 = as + (size_t)i * lda;
    __global const float* r1 = r0 + lda;
    __global const float* r2 = r1 + lda;
    __global const float* r3 = r2 + lda;
    uint l = 0;
    for (; l < kc4; l += 4) {
      const float4 v0 = *(__global const float4u*)(r0 + l), v1 = *(__global const float4u*)(r1 + l);
      const float4 v2 = *(__global const float4u*)(r2 + l), v3 = *(__global const float4u*)(r3 + l);
      *(__local float4u*)(dst + (l + 0) * MR + i) = (float4)(v0.x, v1.x, v2.x, v3.x);
      *(__local float4u*)(dst + (l + 1) * MR + i) = (float4)(v0.y, v1.y, v2.y, v3.y);
      *(__local float4u*)(dst + (l + 2) * MR + i) = (float4)(v0.z, v1.z, v2.z, v3.z);
      *(__local float4u*)(dst + (l + 3) * MR + i) = (float4)(v0.w, v1.w, v2.w, v3.w);
    }
    for (; l < kc; ++l)
      for (uint u = 0; u < 4; ++u) dst[l * MR + i + u] = as[(size_t)(i + u) * lda + l];
  }
  for (uint i = mv4; i < MR; ++i) {
    if (i < mv) {
      __global const float* row = as + (size_t)i * lda;
      for (uint l = 0; l < kc; ++l) dst[l * MR + i] = row[l];
    } else {
      for (uint l = 0; l < kc; ++l) dst[l * MR + i] = 0.0f;
    }
  }
  return;
#endif
  if (mv == MR) {
    for (uint l = 0; l < kc; ++l)
#pragma unroll
      for (int v = 0; v < MV; ++v) LSTORE16(dst + l * MR + v * 16, LOAD16(as + (size_t)l * lda + v * 16));
  } else {
    for (uint l = 0; l < kc; ++l)
      for (uint i = 0; i < MR; ++i) dst[l * MR + i] = i < mv ? as[(size_t)l * lda + i] : 0.0f;
  }
}

// Packs op(B)[kb:kb+kc, j0:j0+NR] into dst (in address space DSPACE) as kc x NR; columns from n on are zeros.
#define SKIRT_GEMM_CPU_PACK_B(NAME, DSPACE)                                                                       \
  __attribute__((always_inline)) inline void NAME(__global const float* restrict b, const uint ldb, const uint n, \
                                                  const uint kb, const uint kc, const uint j0,                    \
                                                  DSPACE float* restrict dst) {                                   \
    if (j0 + NR <= n) {                                                                                           \
      SKIRT_GEMM_CPU_PACK_B_FULL(DSPACE)                                                                          \
    } else {                                                                                                      \
      for (uint l = 0; l < kc; ++l)                                                                               \
        for (int j = 0; j < NR; ++j) dst[l * NR + j] = j0 + j < n ? B_AT(kb + l, j0 + j) : 0.0f;                  \
    }                                                                                                             \
  }
#if defined(TRANS_B) && NR % 4 == 0
// Row l of the panel is NR consecutive floats of b: copied as float4s.
#define SKIRT_GEMM_CPU_PACK_B_FULL(DSPACE)                                                         \
  for (uint l = 0; l < kc; ++l)                                                                    \
    _Pragma("unroll") for (int q = 0; q < NR / 4; ++q) * (DSPACE float4u*)(dst + l * NR + 4 * q) = \
        *(__global const float4u*)(b + (size_t)(kb + l) * ldb + j0 + 4 * q);
#elif defined(TRANS_B)
#define SKIRT_GEMM_CPU_PACK_B_FULL(DSPACE) \
  for (uint l = 0; l < kc; ++l) _Pragma("unroll") for (int j = 0; j < NR; ++j) dst[l * NR + j] = B_AT(kb + l, j0 + j);
#else
// Columns of B are contiguous along l: float4 loads of four l from each of the NR columns, stored as four
// rows of the panel (a scalar column-by-column copy cost the k-outer weight gradients about half their rate).
#define SKIRT_GEMM_CPU_PACK_B_FULL(DSPACE)                                                                   \
  uint l = 0;                                                                                                \
  for (; l + 4 <= kc; l += 4) {                                                                              \
    float4 v[NR];                                                                                            \
    _Pragma("unroll") for (int j = 0; j < NR; ++j) v[j] = *(__global const float4u*)(&B_AT(kb + l, j0 + j)); \
    _Pragma("unroll") for (int u = 0; u < 4; ++u) _Pragma("unroll") for (int j = 0; j < NR; ++j)             \
        dst[(l + u) * NR + j] = v[j][u];                                                                     \
  }                                                                                                          \
  for (; l < kc; ++l) _Pragma("unroll") for (int j = 0; j < NR; ++j) dst[l * NR + j] = B_AT(kb + l, j0 + j);
#endif
SKIRT_GEMM_CPU_PACK_B(skirt_gemm_cpu_pack_b_g, __global)
SKIRT_GEMM_CPU_PACK_B(skirt_gemm_cpu_pack_b_l, __local)

// bp[z][jt][l][0:NR] = op(B[z])(l, jt*NR + 0:NR) (zeros past n), for a k x n op(B): ceil(n/NR) panels
// of k x NR. Launch (ceil(n/NR), ceil(k/KC), batch), local (1, 1, 1).
__kernel void skirt_gemm_cpu_pack_b(const uint n, const uint k, __global const float* b, const uint b_off,
                                    const uint ldb, const uint b_zs, __global float* bp) {
  const uint jt = get_global_id(0), kb = get_global_id(1) * KC, z = get_global_id(2);
  const uint ntn = (n + NR - 1) / NR;
  if (jt >= ntn || kb >= k) return;
  b += b_off + (size_t)z * b_zs;
  skirt_gemm_cpu_pack_b_g(b, ldb, n, kb, min((uint)KC, k - kb), jt * NR,
                          bp + ((size_t)z * ntn + jt) * k * NR + (size_t)kb * NR);
}

// A task's share of C: frame z, rows [r0, r1) (rows per task; none past m), and ntn column tiles of NR.
#define GEMM_CPU_TASK()                                  \
  const uint t = get_global_id(0), z = get_global_id(1); \
  const uint r0 = t * rows;                              \
  if (r0 >= m) return;                                   \
  const uint r1 = min(m, r0 + rows);                     \
  const uint ntn = (n + NR - 1) / NR

// C[z] (rows [t*rows, (t+1)*rows) of it) from A[z] and bp[z] = skirt_gemm_cpu_pack_b's op(B[z]).
// Launch (tasks, batch), local (1, 1); apack: KC * MR floats. rows: a multiple of MR.
__kernel void skirt_gemm_cpu(const uint m, const uint n, const uint k, const uint rows, const float alpha,
                             __global const float* a, const uint a_off, const uint lda, const uint a_zs,
                             __global const float* bp, const float beta, __global float* c, const uint c_off,
                             const uint ldc, const uint c_zs, __local float* apack) {
  GEMM_CPU_TASK();
  a += a_off + (size_t)z * a_zs;
  bp += (size_t)z * ntn * k * NR;
  c += c_off + (size_t)z * c_zs;
  skirt_gemm_cpu_pack_a(a + r0, lda, min((uint)KC, k), min((uint)MR, r1 - r0), apack);
  for (uint i0 = r0; i0 < r1; i0 += MR) {
    const uint mv = min((uint)MR, r1 - i0);
    for (uint kb = 0; kb < k; kb += KC) {
      const uint kc = min((uint)KC, k - kb);
      // The A block packed after this one: (i0, kb + KC), else (i0 + MR, 0) while i0 + MR < r1.
      uint ni = i0, nk = kb + KC;
      if (nk >= k) ni += MR, nk = 0;
      const uint nkc = min((uint)KC, k - nk);
      __global const float* pf = a + ni + (size_t)nk * lda;
      for (uint jt = 0; jt < ntn; ++jt) {
        const uint j0 = jt * NR;
        __global float* cp = c + i0 + (size_t)j0 * ldc;
        __global const float* bq = bp + ((size_t)jt * k + kb) * NR;
        // The first MV panels each prefetch one line (16 floats) of every row of the next A block
        // (prefetches never fault, so rows past the block are harmless).
        if (ni < r1 && jt < MV)
          skirt_gemm_cpu_tile_gpf(apack, bq, kc, cp, ldc, alpha, beta, kb == 0, mv, min((uint)NR, n - j0), pf + jt * 16,
                                  lda, 0);
        else
          skirt_gemm_cpu_tile_g(apack, bq, kc, cp, ldc, alpha, beta, kb == 0, mv, min((uint)NR, n - j0), pf, 0, 0);
      }
      if (ni < r1) skirt_gemm_cpu_pack_a(a + ni + (size_t)nk * lda, lda, nkc, min((uint)MR, r1 - ni), apack);
    }
  }
}

// Prefetch jobs of the k-outer driver for the block at k = nkb (kc steps each, stride *pf_ld): the A block
// (rows x kc) then the B block (kc x nc). A run contiguous along k (A^T rows, B columns) gives a job per
// line of 16 k steps per group of kc runs; a run contiguous along rows/columns a job per 16 of them.
#ifdef TRANS_A
#define SKIRT_KO_AJOBS(rows, kc) (((rows) + (kc)-1) / (kc) * (((kc) + 15) / 16))
#else
#define SKIRT_KO_AJOBS(rows, kc) (((rows) + 15) / 16)
#endif
#ifdef TRANS_B
#define SKIRT_KO_BJOBS(nc, kc) (((nc) + 15) / 16)
#else
#define SKIRT_KO_BJOBS(nc, kc) (((nc) + (kc)-1) / (kc) * (((kc) + 15) / 16))
#endif
inline uint skirt_gemm_cpu_kouter_jobs(const uint rows, const uint nc, const uint kc) {
  return SKIRT_KO_AJOBS(rows, kc) + SKIRT_KO_BJOBS(nc, kc);
}
inline __global const float* skirt_gemm_cpu_kouter_job(uint u, __global const float* a, const uint lda,
                                                       __global const float* b, const uint ldb, const uint r0,
                                                       const uint rows, const uint jb, const uint nc, const uint nkb,
                                                       const uint kc, uint* pf_ld) {
  const uint lines = (kc + 15) / 16;
  const uint aj = SKIRT_KO_AJOBS(rows, kc);
  if (u < aj) {
    *pf_ld = lda;
#ifdef TRANS_A
    return a + (size_t)(r0 + u / lines * kc) * lda + nkb + 16 * (u % lines);
#else
    return a + r0 + 16 * u + (size_t)nkb * lda;
#endif
  }
  u -= aj;
  *pf_ld = ldb;
#ifdef TRANS_B
  return b + jb + 16 * u + (size_t)nkb * ldb;
#else
  return b + (size_t)(jb + u / lines * kc) * ldb + nkb + 16 * (u % lines);
#endif
}

// Small m, long k: work-item (t, z) updates rows [t*rows, (t+1)*rows) of C[z] over k = klen (klast for
// the last z); per k block it packs op(B)[kb:kb+kc, jb:jb+nc_max] (bpack: KC * nc_max floats, nc_max a
// multiple of NR) and A[r0:r1, kb:kb+kc] (apack: KC * rows floats), then updates every tile of the block.
// Launch (tasks, zcount), local (1, 1). The z strides are in elements.
__kernel void skirt_gemm_cpu_kouter(const uint m, const uint n, const uint klen, const uint klast, const uint rows,
                                    const uint nc_max, const float alpha, __global const float* a, const uint a_off,
                                    const uint lda, const uint a_zs, __global const float* b, const uint b_off,
                                    const uint ldb, const uint b_zs, const float beta, __global float* c,
                                    const uint c_off, const uint ldc, const uint c_zs, __local float* bpack,
                                    __local float* apack) {
  const uint t = get_global_id(0), z = get_global_id(1);
  const uint r0 = t * rows;
  if (r0 >= m) return;
  const uint r1 = min(m, r0 + rows);
  const uint k = z + 1 == get_global_size(1) ? klast : klen;
  a += a_off + (size_t)z * a_zs;
  b += b_off + (size_t)z * b_zs;
  c += c_off + (size_t)z * c_zs;
  for (uint jb = 0; jb < n; jb += nc_max) {
    const uint ntn = (min(nc_max, n - jb) + NR - 1) / NR;
    for (uint kb = 0; kb < k; kb += KC) {
      const uint kc = min((uint)KC, k - kb);
      for (uint jt = 0; jt < ntn; ++jt) skirt_gemm_cpu_pack_b_l(b, ldb, n, kb, kc, jb + jt * NR, bpack + jt * kc * NR);
      for (uint i0 = r0; i0 < r1; i0 += MR)
        skirt_gemm_cpu_pack_a(a + A_OFF(i0, kb), lda, kc, min((uint)MR, r1 - i0), apack + (i0 - r0) * kc);
      // The packs read hundreds of short strided runs (rows of A^T, columns of B), too many streams for the
      // hardware prefetcher: while the tiles of this block run, the first tiles prefetch the next block,
      // one cache line per k step, as "jobs" of kc lines each (kouter_prefetch below).
      const uint nkb = kb + KC;
      const uint pjobs = nkb < k ? skirt_gemm_cpu_kouter_jobs(r1 - r0, min(nc_max, n - jb), kc) : 0;
      uint tile = 0;
      for (uint i0 = r0; i0 < r1; i0 += MR) {
        const uint mv = min((uint)MR, r1 - i0);
        for (uint jt = 0; jt < ntn; ++jt, ++tile) {
          const uint j0 = jb + jt * NR;
          __global float* cp = c + i0 + (size_t)j0 * ldc;
          if (tile < pjobs) {
            uint pf_ld;
            __global const float* pf =
                skirt_gemm_cpu_kouter_job(tile, a, lda, b, ldb, r0, r1 - r0, jb, min(nc_max, n - jb), nkb, kc, &pf_ld);
            skirt_gemm_cpu_tile_lpf(apack + (i0 - r0) * kc, bpack + jt * kc * NR, kc, cp, ldc, alpha, beta, kb == 0, mv,
                                    min((uint)NR, n - j0), pf, pf_ld, 0);
          } else {
            skirt_gemm_cpu_tile_l(apack + (i0 - r0) * kc, bpack + jt * kc * NR, kc, cp, ldc, alpha, beta, kb == 0, mv,
                                  min((uint)NR, n - j0), a, 0, 0);
          }
        }
      }
    }
  }
}

#ifdef CONV_KS
// Implicit im2col for stride-1 convolutions (CONV_KS x CONV_KS taps, padding pd): C = A * op(B) with
// A(i, l) = x[ci][oy + ky - pd][ox + kx - pd] (0 outside the map) for output pixel i = oy * wo + ox of
// one frame and tap l = (ci * CONV_KS + ky) * CONV_KS + kx (nn_im2col.cl's row order), packed straight
// from the map: no im2col matrix (K times the map's size) is written and read back.
#define CONV_T (CONV_KS * CONV_KS)

// Packs A[i0:i0+mv, kb:kb+kc] into dst as kc x MR (rows from mv on zero). The mv pixels are runs along
// output rows; each run reads one input row, contiguous but for the padding at its ends.
__attribute__((always_inline)) inline void skirt_gemm_cpu_pack_conv_runs(__global const float* x, const uint hi,
                                                                         const uint wi, const uint wo, const int pd,
                                                                         const uint i0, const uint mv, const uint kb,
                                                                         const uint kc, __local float* dst) {
  const uint oy0 = i0 / wo, ox0 = i0 - oy0 * wo;
  for (uint l = 0; l < kc; ++l) {
    const uint t = kb + l, ci = t / CONV_T, r = t - ci * CONV_T;
    const int ky = (int)(r / CONV_KS), kx = (int)(r - (r / CONV_KS) * CONV_KS);
    __global const float* xc = x + (size_t)ci * hi * wi;
    __local float* d = dst + l * MR;
    uint i = 0, oy = oy0, ox = ox0;
    while (i < mv) {
      const int len = (int)min(mv - i, wo - ox);
      const int iy = (int)oy + ky - pd;
      if (iy < 0 || iy >= (int)hi) {
        for (int j = 0; j < len; ++j) d[i + j] = 0.0f;
      } else {
        __global const float* row = xc + (size_t)iy * wi;
        const int sx = (int)ox + kx - pd;  // input column of the run's first pixel
        const int ja = clamp(-sx, 0, len), jb = clamp((int)wi - sx, ja, len);
        for (int j = 0; j < ja; ++j) d[i + j] = 0.0f;
        for (int j = ja; j < jb; ++j) d[i + j] = row[sx + j];
        for (int j = jb; j < len; ++j) d[i + j] = 0.0f;
      }
      i += (uint)len;
      ox = 0;
      ++oy;
    }
    for (; i < MR; ++i) d[i] = 0.0f;
  }
}

// The same for a whole tile (mv == MR) of a map whose output rows are multiples of 16 pixels: each
// 16-pixel chunk lies in one row, so a tap of a chunk is one unaligned float16 load (scalar only where
// the chunk overhangs the map's left or right edge). The tap (ci, ky, kx) advances by counting, not by
// dividing l; chunks clear of every edge (most of a large map) load without bounds tests.
__attribute__((always_inline)) inline void skirt_gemm_cpu_pack_conv_16(__global const float* x, const uint hi,
                                                                       const uint wi, const uint wo, const int pd,
                                                                       const uint i0, const uint kb, const uint kc,
                                                                       __local float* dst) {
  int cy[MV], cx[MV];
  int interior = 1;
#pragma unroll
  for (int q = 0; q < MV; ++q) {
    const uint p = i0 + 16 * q;
    cy[q] = (int)(p / wo) - pd;
    cx[q] = (int)(p - (p / wo) * wo) - pd;
    interior &= cy[q] >= 0 && cy[q] + CONV_KS <= (int)hi && cx[q] >= 0 && cx[q] + CONV_KS - 1 + 16 <= (int)wi;
  }
  const uint ci0 = kb / CONV_T, r0 = kb - ci0 * CONV_T;
  int ky = (int)(r0 / CONV_KS), kx = (int)(r0 - (r0 / CONV_KS) * CONV_KS);
  __global const float* xc = x + (size_t)ci0 * hi * wi;
  if (interior) {
    for (uint l = 0; l < kc; ++l) {
      __global const float* t = xc + (size_t)ky * wi + kx;
#pragma unroll
      for (int q = 0; q < MV; ++q) LSTORE16(dst + l * MR + 16 * q, LOAD16(t + (size_t)cy[q] * wi + cx[q]));
      if (++kx == CONV_KS) {
        kx = 0;
        if (++ky == CONV_KS) ky = 0, xc += (size_t)hi * wi;
      }
    }
    return;
  }
  for (uint l = 0; l < kc; ++l) {
#pragma unroll
    for (int q = 0; q < MV; ++q) {
      const int iy = cy[q] + ky, sx = cx[q] + kx;
      float16 v = (float16)(0.0f);
      if (iy >= 0 && iy < (int)hi) {
        __global const float* row = xc + (size_t)iy * wi;
        if (sx >= 0 && sx + 16 <= (int)wi) {
          v = LOAD16(row + sx);
        } else {
          float e[16];
          for (int j = 0; j < 16; ++j) e[j] = sx + j >= 0 && sx + j < (int)wi ? row[sx + j] : 0.0f;
          v = vload16(0, e);
        }
      }
      LSTORE16(dst + l * MR + 16 * q, v);
    }
    if (++kx == CONV_KS) {
      kx = 0;
      if (++ky == CONV_KS) ky = 0, xc += (size_t)hi * wi;
    }
  }
}

// C[z] (m = ho*wo pixels x n, ldc) = [beta C[z] +] A[z] * op(B) (+ bias[j]) with A[z] the implicit im2col
// of frame z of x (channel stride hi*wi, frame stride x_bs) and bp = skirt_gemm_cpu_pack_b's op(B) (k =
// c_in * CONV_T, shared by the frames). Launch (tasks, batch), local (1, 1); apack: KC * MR floats.
__kernel void skirt_gemm_cpu_conv(const uint m, const uint n, const uint k, const uint rows, __global const float* x,
                                  const uint x_off, const uint x_bs, const uint hi, const uint wi, const uint wo,
                                  const int pd, __global const float* bp, const float beta, __global float* c,
                                  const uint c_off, const uint ldc, const uint c_zs, __global const float* bias,
                                  const uint b_off, const int has_bias, __local float* apack) {
  GEMM_CPU_TASK();
  x += x_off + (size_t)z * x_bs;
  c += c_off + (size_t)z * c_zs;
  for (uint i0 = r0; i0 < r1; i0 += MR) {
    const uint mv = min((uint)MR, r1 - i0);
    for (uint kb = 0; kb < k; kb += KC) {
      const uint kc = min((uint)KC, k - kb);
      if (mv == MR && wo % 16 == 0)
        skirt_gemm_cpu_pack_conv_16(x, hi, wi, wo, pd, i0, kb, kc, apack);
      else
        skirt_gemm_cpu_pack_conv_runs(x, hi, wi, wo, pd, i0, mv, kb, kc, apack);
      for (uint jt = 0; jt < ntn; ++jt) {
        const uint j0 = jt * NR;
        __global const float* bq = bp + ((size_t)jt * k + kb) * NR;
        __global const float* bj = has_bias && kb == 0 ? bias + b_off + j0 : 0;
        skirt_gemm_cpu_tile_g(apack, bq, kc, c + i0 + (size_t)j0 * ldc, ldc, 1.0f, beta, kb == 0, mv,
                              min((uint)NR, n - j0), x, 0, bj);
      }
    }
  }
}
#endif
