// gemm.hpp: the library's one GEMM entry point, column-major like BLAS:
//   C[b] = alpha * op(A[b]) * op(B[b]) + beta * C[b],   b < batch,
// op(A) is m x k, op(B) is k x n, C is m x n, all column-major with leading dimensions and element
// offsets. Three routes: skinny shapes (n <= 16 or k <= 16 with op(A)=A) go to our own kernel (CLBlast
// runs those at ~2 GFLOP/s); on PoCL CPU devices op(A)=A goes to our CPU GEMM kernel
// (kernels/gemm_cpu.cl, 2-4x tuned CLBlast there, bench/NOTES-gemm.md); the rest goes to CLBlast.
//
// The fast layout for point MLPs (stack.md, pitfall 2): activations channel-first X[K][M] (A, lda=M,
// no transpose), weights W[K][N] (B, ldb=N, transposed), output Y[N][M]; M padded to kGemmPointPad,
// K and N multiples of 16. Then CLBlast runs its Xgemm kernel alone, with no pad/transpose copies.
// Other layouts make CLBlast allocate temporary copies per call, released when the call completes:
// a host loop that enqueues hundreds of such calls without waiting (clFinish or a blocking read)
// holds all of them at once, so long loops should sync now and then.
#pragma once

#include <cstddef>

#include "runtime/cl.hpp"

namespace skirt {

class Runtime;
class Buffer;
struct DeviceInfo;

enum class Trans { kNo, kYes };

// Point counts of activations should be padded to a multiple of this (Xgemm's MWG).
constexpr size_t kGemmPointPad = 128;

struct GemmBatch {
  size_t count = 1;
  size_t a_stride = 0, b_stride = 0, c_stride = 0;  // in elements
};

void gemm(Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k, float alpha, cl_mem a, size_t a_off,
          size_t lda, cl_mem b, size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc,
          const GemmBatch& batch = {});

// A stride-1 convolution's product without its im2col matrix (gemm_conv.cpp): for frames z < batch,
//   C[z] (ho*wo x n, column-major, ld ho*wo, at c_off + z * c_zs) = [beta C[z] +] im2col(x[z]) * W (+ bias[j])
// with x[z] the frame's c_in x hi x wi map (channel stride hi*wi, at x_off + z * x_bs), ks x ks taps,
// zero padding pd (ho = hi + 2 pd - ks + 1), and W (K x n, ld K, K = c_in*ks*ks: a conv weight
// [n][c_in][ks][ks] as stored). Only where gemm() would take the CPU kernel; returns false, having
// enqueued nothing, elsewhere (the caller then runs im2col and gemm()).
struct ImplicitConv {
  cl_mem x = nullptr;
  size_t x_off = 0, x_bs = 0, batch = 1, c_in = 0, hi = 0, wi = 0, ks = 3, pd = 1;
};
bool gemm_implicit_conv(Runtime& rt, const ImplicitConv& cv, size_t n, cl_mem w, size_t w_off, float beta, cl_mem c,
                        size_t c_off, size_t c_zs, cl_mem bias = nullptr, size_t b_off = 0);

// The CPU GEMM kernel with a per-column epilogue in its tile store (gemm_epilogue.cpp,
// kernels/gemm_cpu_epi.cl), for the BatchNorm next to a point MLP's product: one not-batched
//   C = A * op(B) + beta C,  op(A) = A (m x k), C m x n (a layer's forward or its input gradient),
// whose rows [0, valid) count (the padding rows of the point layout do not). Each of `chunks` row
// chunks writes its sums per channel (column j = col0 + channel) to `part` (resized by the call):
// - kColumnStats: part[(j*chunks + p)*3 + {0,1,2}] = (count, mean, M2) of column j over the chunk.
// - kBnGrad: C holds dy, the gradient at y = act(gamma xhat + beta) with xhat = (x + bias - mean) * rstd
//   (x: the BN's input, [n][x_ld] at x_off; stats: [mean | rstd]; bias, gamma, beta in params at the
//   given offsets, -1 for none); on rows below valid, C becomes dz = dy * act'(gamma xhat + beta) and
//   part[(j*chunks + p)*2 + {0,1}] = (sum dz, sum dz xhat).
// Only where gemm() would take the CPU kernel with its streaming driver; returns false, having enqueued
// nothing, elsewhere (the caller then runs gemm() and its own passes).
struct GemmEpilogue {
  enum class Kind { kColumnStats = 1, kBnGrad = 2 };
  Kind kind = Kind::kColumnStats;
  size_t valid = 0;
  size_t col0 = 0, cols = 0;  // the BN's channels are columns [col0, col0 + cols) of C (cols 0: all n)
  Buffer* part = nullptr;
  size_t chunks = 0;  // set by the call
  cl_mem x = nullptr, stats = nullptr, params = nullptr;
  size_t x_off = 0, x_ld = 0;
  long g_off = -1, be_off = -1, bias_off = -1;
  int act = 0;  // nn/ops.hpp ActKind
  float p0 = 0.f, p1 = 0.f;
};
bool gemm_epilogue(Runtime& rt, Trans tb, size_t m, size_t n, size_t k, cl_mem a, size_t a_off, size_t lda, cl_mem b,
                   size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc, GemmEpilogue& epi);

// Which path gemm() takes for a shape on rt's device: "skinny", "cpu" or "clblast" (exposed for tests
// and benchmarks). The "cpu" path falls back to CLBlast where an offset or stride is >= 2^32 elements or
// the device's local memory cannot hold the kernel's packs (24 KiB for the streaming driver; the k-split
// driver shrinks its rows per work-item to fit, 512 KiB on PoCL holds them all).
const char* gemm_path(const Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k);
const char* gemm_path(const DeviceInfo& device, Trans ta, Trans tb, size_t m, size_t n, size_t k);
// The same for a PoCL CPU device (kept for callers without a Runtime at hand).
const char* gemm_path(Trans ta, Trans tb, size_t m, size_t n, size_t k);

// Forces CLBlast for every shape (benchmarks compare the paths); overrides gemm_set_cpu_kernel.
void gemm_force_clblast(bool on);

// The CPU kernel route: kAuto (default) takes it on PoCL CPU devices for op(A)=A; kNever keeps CLBlast;
// kAlways takes it for op(A)=A on any device (tests). The SKIRT_GEMM_CPU environment variable sets the
// initial mode: 0/off = kNever, 1/on/always = kAlways.
enum class GemmCpuKernel { kAuto, kNever, kAlways };
void gemm_set_cpu_kernel(GemmCpuKernel mode);
GemmCpuKernel gemm_cpu_kernel();

}  // namespace skirt
