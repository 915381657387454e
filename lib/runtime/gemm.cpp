// gemm.cpp: argument checks, the skinny-shape kernels and the CLBlast route of gemm().
#include "runtime/gemm.hpp"

#include <clblast.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

namespace {

// Skinny shapes go to our kernel below this size (CLBlast's direct kernel is ~30x slower there).
constexpr size_t kSkinnyMax = 16;
std::atomic<bool> g_force_clblast{false};

// How many slices to split the inner dimension into. On GPUs: enough that the output tiles times
// slices keep every compute unit busy (two work-groups each), with slices of at least 1024 along k.
// On CPUs (PoCL runs a work-group's work-items one after another, each over the whole k range, so
// a long k streams both operands from memory once per work-item): slices of ~1024 along k, whose
// panels stay in the core's L2, as many as k needs (measured on the 256x256, k = 191,744 weight
// gradient: 2 slices 2.2 GFLOP/s).
size_t k_split(Runtime& rt, size_t m, size_t n, size_t k) {
  if (k < 4096) return 1;
  if (rt.info().type & CL_DEVICE_TYPE_CPU) return std::min<size_t>(k / 1024, 512);
  const size_t tiles = div_up(m, 128) * div_up(n, 128);
  const size_t want = 4 * std::max<size_t>(1, rt.info().compute_units);
  if (tiles >= want) return 1;
  return std::min<size_t>({div_up(want, tiles), k / 1024, 64});
}

size_t mem_size(cl_mem m) {
  size_t s = 0;
  cl_check(clGetMemObjectInfo(m, CL_MEM_SIZE, sizeof(s), &s, nullptr), "clGetMemObjectInfo(CL_MEM_SIZE)");
  return s;
}

// Checks that a column-major rows x cols matrix (ld, offset, batch stride) lies inside its buffer.
void check_matrix(const char* name, cl_mem m, size_t rows, size_t cols, size_t off, size_t ld, size_t stride,
                  size_t batch) {
  require(m != nullptr, ErrorCode::kInvalidArgument, std::string("gemm: matrix ") + name + " is NULL");
  require(ld >= rows && ld > 0, ErrorCode::kInvalidSize,
          std::string("gemm: leading dimension of ") + name + " (" + std::to_string(ld) + ") < rows (" +
              std::to_string(rows) + ")");
  const size_t last = off + (batch - 1) * stride + (cols - 1) * ld + rows;  // one past the last element
  require(last * sizeof(float) <= mem_size(m), ErrorCode::kInvalidSize,
          std::string("gemm: matrix ") + name + " (" + std::to_string(rows) + "x" + std::to_string(cols) + ", ld " +
              std::to_string(ld) + ", offset " + std::to_string(off) + ") does not fit its buffer");
}

const char* clblast_status_text(clblast::StatusCode s) {
  switch (s) {
    case clblast::StatusCode::kOpenCLOutOfResources:
      return "out of resources";
    case clblast::StatusCode::kOpenCLOutOfHostMemory:
      return "out of host memory";
    case clblast::StatusCode::kTempBufferAllocFailure:
      return "temporary buffer allocation failed";
    case clblast::StatusCode::kOpenCLBuildProgramFailure:
      return "kernel build failed";
    case clblast::StatusCode::kInvalidLocalThreadsDim:
      return "invalid work-group size (bad tuning parameters?)";
    default:
      return "error";
  }
}

}  // namespace

void gemm_force_clblast(bool on) { g_force_clblast = on; }

const char* gemm_path(Trans ta, Trans tb, size_t m, size_t n, size_t k) {
  if (!g_force_clblast && ta == Trans::kNo && (n <= kSkinnyMax || k <= kSkinnyMax)) return "skinny";
  return "clblast";
}

void gemm(Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k, float alpha, cl_mem a, size_t a_off,
          size_t lda, cl_mem b, size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc,
          const GemmBatch& batch) {
  if (m == 0 || n == 0 || batch.count == 0) return;
  require(k > 0, ErrorCode::kInvalidSize, "gemm: inner dimension k must be > 0");
  const size_t ar = ta == Trans::kNo ? m : k, ac = ta == Trans::kNo ? k : m;
  const size_t br = tb == Trans::kNo ? k : n, bc = tb == Trans::kNo ? n : k;
  check_matrix("A", a, ar, ac, a_off, lda, batch.a_stride, batch.count);
  check_matrix("B", b, br, bc, b_off, ldb, batch.b_stride, batch.count);
  check_matrix("C", c, m, n, c_off, ldc, batch.c_stride, batch.count);
  require(m < (1u << 31) && n < (1u << 31) && k < (1u << 31), ErrorCode::kInvalidSize, "gemm: dimension too large");

  static const bool trace = std::getenv("SKIRT_GEMM_TRACE") != nullptr;
  std::chrono::steady_clock::time_point t0;
  if (trace) {
    rt.finish();
    t0 = std::chrono::steady_clock::now();
  }
  struct Tracer {
    bool on;
    Runtime& rt;
    std::chrono::steady_clock::time_point t0;
    size_t m, n, k, count;
    int ta, tb;
    ~Tracer() {
      if (!on) return;
      rt.finish();
      std::fprintf(stderr, "gemm ta=%d tb=%d m=%zu n=%zu k=%zu batch=%zu: %.3f ms\n", ta, tb, m, n, k, count,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
    }
  } tracer{trace, rt, t0, m, n, k, batch.count, int(ta), int(tb)};
  if (std::string(gemm_path(ta, tb, m, n, k)) == "skinny") {
    const bool small_n = n <= kSkinnyMax;
    std::string defines = small_n ? "-DSK_N=" + std::to_string(n) : "-DSK_K=" + std::to_string(k);
    if (tb == Trans::kYes) defines += " -DTRANS_B";
    // Rows in float4 when every row offset is 4-aligned (the padded point layout always is).
    const bool vec4 = small_n && m % 4 == 0 && lda % 4 == 0 && ldc % 4 == 0 && a_off % 4 == 0 && c_off % 4 == 0 &&
                      batch.a_stride % 4 == 0 && batch.c_stride % 4 == 0;
    const char* name = small_n ? (vec4 ? "skirt_gemm_small_n4" : "skirt_gemm_small_n") : "skirt_gemm_small_k";
    cl_kernel kern = rt.kernel("gemm_skinny", name, defines);
    const cl_uint other = static_cast<cl_uint>(small_n ? k : n);
    set_args(kern, cl_uint(m), other, alpha, a, cl_uint(a_off), cl_uint(lda), cl_uint(batch.a_stride), b,
             cl_uint(b_off), cl_uint(ldb), cl_uint(batch.b_stride), beta, c, cl_uint(c_off), cl_uint(ldc),
             cl_uint(batch.c_stride));
    launch2d(rt, kern, vec4 ? m / 4 : m, batch.count, 64, 1);
    return;
  }

  const auto cta = ta == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  const auto ctb = tb == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  clblast::StatusCode s;
  const size_t slices = batch.count == 1 ? k_split(rt, m, n, k) : 1;
  if (slices > 1) {
    // A long inner dimension over few output tiles (the weight gradients: out x in summed over all
    // points) would run on one or two work-groups: split k into slices computed as one strided batch
    // of partial products, then sum them.
    const size_t kc = round_up(div_up(k, slices), 128), full = k / kc, rem = k - full * kc;
    const size_t nsl = full + (rem ? 1 : 0), mn = m * n;
    Buffer& t = rt.scratch(kScratchGemmSlices, nsl * mn * sizeof(float));
    const size_t a_step = ta == Trans::kNo ? kc * lda : kc, b_step = tb == Trans::kNo ? kc : kc * ldb;
    s = clblast::GemmStridedBatched<float>(clblast::Layout::kColMajor, cta, ctb, m, n, kc, 1.f, a, a_off, lda, a_step,
                                           b, b_off, ldb, b_step, 0.f, t.mem(), 0, m, mn, full, rt.queue_ptr(),
                                           nullptr);
    if (s == clblast::StatusCode::kSuccess && rem)
      s = clblast::Gemm<float>(clblast::Layout::kColMajor, cta, ctb, m, n, rem, 1.f, a, a_off + full * a_step, lda, b,
                               b_off + full * b_step, ldb, 0.f, t.mem(), full * mn, m, rt.queue_ptr(), nullptr);
    if (s == clblast::StatusCode::kSuccess) {
      cl_kernel kr = rt.kernel("util", "skirt_util_sum_slices");
      set_args(kr, t, cl_uint(nsl), cl_uint(m), cl_uint(n), alpha, beta, c, cl_uint(c_off), cl_uint(ldc));
      launch2d(rt, kr, m, n, 64, 4);
      return;
    }
  } else if (batch.count == 1) {
    s = clblast::Gemm<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda, b, b_off, ldb, beta,
                             c, c_off, ldc, rt.queue_ptr(), nullptr);
  } else {
    s = clblast::GemmStridedBatched<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda,
                                           batch.a_stride, b, b_off, ldb, batch.b_stride, beta, c, c_off, ldc,
                                           batch.c_stride, batch.count, rt.queue_ptr(), nullptr);
  }
  if (s != clblast::StatusCode::kSuccess) {
    const bool oom = s == clblast::StatusCode::kOpenCLOutOfResources ||
                     s == clblast::StatusCode::kOpenCLOutOfHostMemory ||
                     s == clblast::StatusCode::kTempBufferAllocFailure;
    fail(oom ? ErrorCode::kOutOfMemory : ErrorCode::kDevice,
         "CLBlast GEMM " + std::to_string(m) + "x" + std::to_string(n) + "x" + std::to_string(k) +
             " failed: " + clblast_status_text(s) + " (status " + std::to_string(static_cast<int>(s)) + ")");
  }
}

}  // namespace skirt
