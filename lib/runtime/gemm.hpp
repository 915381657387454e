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
// The register width in floats the CPU kernel's micro-tile is shaped for: 16 (AVX-512: 32 x 12 or 48 x 8
// tiles), 8 (AVX2: 16 x 6), 4 (SSE: 16 x 3); 0 (default) takes the device's preferred float vector width.
// The SKIRT_GEMM_CPU_VW environment variable sets the initial value (tests and benchmarks pick a shape).
void gemm_set_cpu_tile_width(size_t floats);

}  // namespace skirt
