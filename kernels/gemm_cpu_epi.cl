// gemm_cpu_epi.cl: skirt_gemm_cpu (gemm_cpu.cl, built here with GEMM_EPI set) with a per-column
// epilogue for the BatchNorm that follows or precedes a point MLP's product (nn/batchnorm.hpp), which
// saves the BN a pass over the product. Each work-item p (of P = the launch's first size) folds the
// tiles of its rows below `valid` (the point layout's padding rows never count) into sums per column
// held in local memory (est), and writes them to epart when its rows are done:
//   GEMM_EPI 1, column statistics of C (the BN's input z): epart[(j*P + p)*3 + {0,1,2}] = (count,
//     mean, M2), M2 the sum of squared deviations from the mean (shifted by the first tile's mean, so
//     |mean| >> std loses nothing); skirt_nn_bn_stats_merge combines them.
//   GEMM_EPI 2, C is the gradient dy at y = act(gamma xhat + beta), xhat = (ex + bias - mean) * rstd with
//     ex the BN's input, estats its [mean | rstd], bias/gamma/beta in eparams: on rows below `valid`, C
//     becomes dz = dy * act'(gamma xhat + beta), and epart[(j*P + p)*2 + {0,1}] = (sum dz, sum dz xhat),
//     skirt_nn_bn_grad_partial's layout, which skirt_nn_bn_grad_stats reads as it is.
// Rows at or past `valid` keep what the product wrote.

//@requires nn_activation
//@requires gemm_cpu

// Without GEMM_EPI (the default build) the program is gemm_cpu.cl alone.
#ifdef GEMM_EPI
#if GEMM_EPI == 1
#define EPI_SLOTS 3
#else
#define EPI_SLOTS 2
#endif

void skirt_gemm_epi_begin(const uint cols, __local float* est) {
  for (uint j = 0; j < EPI_SLOTS * cols; ++j) est[j] = 0.0f;
}

// Folds the stored tile at cp (rows i0..i0+mv of C, columns j0..j0+nv) into est: column ecol0 + c is
// channel c of the BN (n = ecols channels).
__attribute__((always_inline)) void skirt_gemm_epi_tile(__global float* cp, const uint ldc, const uint i0,
                                                        const uint mv, const uint j0, const uint nv,
                                                        const uint r0 SKIRT_GEMM_EPI_PARAMS) {
  const uint vr = i0 < valid ? min(mv, valid - i0) : 0;
  if (vr == 0) return;
  const uint n = ecols;
  for (uint jj = 0; jj < nv; ++jj) {
    if (j0 + jj < ecol0 || j0 + jj - ecol0 >= ecols) continue;
    const uint c = j0 + jj - ecol0;  // the BN's channel
    __global float* col = cp + (size_t)jj * ldc;
    float s1 = 0.0f, s2 = 0.0f;
#if GEMM_EPI == 1
    // The work-item's first tile sets the column's shift: its own mean.
    const int first = i0 == r0;
    float sh = first ? 0.0f : est[c];
    if (vr == MR) {
      float16 v[MV];
#pragma unroll
      for (int q = 0; q < MV; ++q) v[q] = LOAD16(col + 16 * q);
      if (first) {
        float16 t = v[0];
#pragma unroll
        for (int q = 1; q < MV; ++q) t += v[q];
        sh = skirt_hsum16(t) * (1.0f / MR);
      }
      float16 a1 = 0.0f, a2 = 0.0f;
#pragma unroll
      for (int q = 0; q < MV; ++q) {
        const float16 d = v[q] - sh;
        a1 += d;
        a2 = mad(d, d, a2);
      }
      s1 = skirt_hsum16(a1);
      s2 = skirt_hsum16(a2);
    } else {
      if (first) {
        float t = 0.0f;
        for (uint i = 0; i < vr; ++i) t += col[i];
        sh = t / (float)vr;
      }
      for (uint i = 0; i < vr; ++i) {
        const float d = col[i] - sh;
        s1 += d;
        s2 = mad(d, d, s2);
      }
    }
    if (first) est[c] = sh;
    est[n + c] += s1;
    est[2 * n + c] += s2;
#else
    const float rstd = estats[n + c];
    const float xsh = ((ehas_bias ? eparams[eb_off + c] : 0.0f) - estats[c]) * rstd;
    const float gam = eaffine ? eparams[eg_off + c] : 1.0f, bet = eaffine ? eparams[ebe_off + c] : 0.0f;
    __global const float* xc = ex + ex_off + (size_t)c * ex_ld + i0;
    if (vr == MR) {
      float16 a1 = 0.0f, a2 = 0.0f;
#pragma unroll
      for (int q = 0; q < MV; ++q) {
        const float16 xh = mad(LOAD16(xc + 16 * q), (float16)(rstd), (float16)(xsh));
        const float16 dz = LOAD16(col + 16 * q) * nn_act_grad(eact, mad(xh, (float16)(gam), (float16)(bet)), ep0, ep1);
        STORE16(col + 16 * q, dz);
        a1 += dz;
        a2 = mad(dz, xh, a2);
      }
      s1 = skirt_hsum16(a1);
      s2 = skirt_hsum16(a2);
    } else {
      for (uint i = 0; i < vr; ++i) {
        const float xh = mad(xc[i], rstd, xsh);
        const float dz = col[i] * nn_act_grad(eact, mad(xh, gam, bet), ep0, ep1);
        col[i] = dz;
        s1 += dz;
        s2 = mad(dz, xh, s2);
      }
    }
    est[c] += s1;
    est[n + c] += s2;
#endif
  }
}

// Writes the work-item's sums (rows [r0, r1) of C) to epart.
void skirt_gemm_epi_end(const uint r0, const uint r1 SKIRT_GEMM_EPI_PARAMS) {
  const size_t P = get_global_size(0), p = get_global_id(0);
  const uint n = ecols;
#if GEMM_EPI == 1
  const uint cnt = r0 < valid ? min(r1, valid) - r0 : 0;
  const float fc = (float)cnt;
  for (uint j = 0; j < n; ++j) {
    __global float* o = epart + ((size_t)j * P + p) * 3;
    const float s1 = est[n + j];
    o[0] = fc;
    o[1] = cnt ? est[j] + s1 / fc : 0.0f;
    o[2] = cnt ? fmax(est[2 * n + j] - s1 * s1 / fc, 0.0f) : 0.0f;
  }
#else
  for (uint j = 0; j < n; ++j) {
    epart[((size_t)j * P + p) * 2] = est[j];
    epart[((size_t)j * P + p) * 2 + 1] = est[n + j];
  }
#endif
}
#endif
