// gemm.cpp: argument checks, the skinny-shape kernels and the CLBlast route of gemm().
#include "runtime/gemm.hpp"

#include <clblast.h>

#include <atomic>
#include <string>

#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

namespace {

// Skinny shapes go to our kernel below this size (CLBlast's direct kernel is ~30x slower there).
constexpr size_t kSkinnyMax = 16;
std::atomic<bool> g_force_clblast{false};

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
          std::string("gemm: matrix ") + name + " (" + std::to_string(rows) + "x" + std::to_string(cols) +
              ", ld " + std::to_string(ld) + ", offset " + std::to_string(off) + ") does not fit its buffer");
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

  if (std::string(gemm_path(ta, tb, m, n, k)) == "skinny") {
    const bool small_n = n <= kSkinnyMax;
    std::string defines = small_n ? "-DSK_N=" + std::to_string(n) : "-DSK_K=" + std::to_string(k);
    if (tb == Trans::kYes) defines += " -DTRANS_B";
    cl_kernel kern = rt.kernel("gemm_skinny", small_n ? "skirt_gemm_small_n" : "skirt_gemm_small_k", defines);
    const cl_uint other = static_cast<cl_uint>(small_n ? k : n);
    set_args(kern, cl_uint(m), other, alpha, a, cl_uint(a_off), cl_uint(lda), cl_uint(batch.a_stride), b,
             cl_uint(b_off), cl_uint(ldb), cl_uint(batch.b_stride), beta, c, cl_uint(c_off), cl_uint(ldc),
             cl_uint(batch.c_stride));
    launch2d(rt, kern, m, batch.count, 64, 1);
    return;
  }

  const auto cta = ta == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  const auto ctb = tb == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  clblast::StatusCode s;
  if (batch.count == 1) {
    s = clblast::Gemm<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda, b, b_off, ldb, beta,
                             c, c_off, ldc, rt.queue_ptr(), nullptr);
  } else {
    s = clblast::GemmStridedBatched<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda,
                                           batch.a_stride, b, b_off, ldb, batch.b_stride, beta, c, c_off, ldc,
                                           batch.c_stride, batch.count, rt.queue_ptr(), nullptr);
  }
  if (s != clblast::StatusCode::kSuccess) {
    const bool oom = s == clblast::StatusCode::kOpenCLOutOfResources || s == clblast::StatusCode::kOpenCLOutOfHostMemory ||
                     s == clblast::StatusCode::kTempBufferAllocFailure;
    fail(oom ? ErrorCode::kOutOfMemory : ErrorCode::kDevice,
         "CLBlast GEMM " + std::to_string(m) + "x" + std::to_string(n) + "x" + std::to_string(k) + " failed: " +
             clblast_status_text(s) + " (status " + std::to_string(static_cast<int>(s)) + ")");
  }
}

}  // namespace skirt
