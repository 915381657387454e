// gemm_epilogue.cpp: gemm_epilogue, the CPU GEMM kernel's streaming driver with a per-column epilogue
// (skirt_gemm_cpu of kernels/gemm_cpu.cl built by kernels/gemm_cpu_epi.cl with GEMM_EPI set).
#include <cstring>
#include <string>

#include "base/error.hpp"
#include "runtime/buffer.hpp"
#include "runtime/gemm.hpp"
#include "runtime/gemm_cpu_plan.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

bool gemm_epilogue(Runtime& rt, Trans tb, size_t m, size_t n, size_t k, cl_mem a, size_t a_off, size_t lda, cl_mem b,
                   size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc, GemmEpilogue& epi) {
  require(epi.part != nullptr && epi.valid <= m, ErrorCode::kInvalidArgument,
          "gemm_epilogue: no part buffer, or more valid rows than C has");
  const bool grad = epi.kind == GemmEpilogue::Kind::kBnGrad;
  require(!grad || (epi.x && epi.stats && epi.params && epi.x_ld >= epi.valid), ErrorCode::kInvalidArgument,
          "gemm_epilogue: the BN gradient epilogue needs x (ld >= valid rows), stats and params");
  const size_t cols = epi.cols ? epi.cols : n;
  require(epi.col0 + cols <= n, ErrorCode::kInvalidArgument, "gemm_epilogue: the BN's columns lie outside C");
  if (m == 0 || n == 0 || k == 0) return false;
  if (std::strcmp(gemm_path(rt, Trans::kNo, tb, m, n, k), "cpu") != 0) return false;
  const size_t local = detail::local_floats(rt.info());
  const detail::CpuPlan p = detail::cpu_plan(rt.info().compute_units, local, m, n, k, 1);
  const size_t slots = grad ? 2 : 3;
  if (p.kouter || p.kc * p.mr() + slots * cols > local) return false;
  const size_t ntn = div_up(n, p.nr);
  const size_t br = tb == Trans::kNo ? k : n, bc = tb == Trans::kNo ? n : k;
  detail::check_matrix("A", a, m, k, a_off, lda, 0, 1);
  detail::check_matrix("B", b, br, bc, b_off, ldb, 0, 1);
  detail::check_matrix("C", c, m, n, c_off, ldc, 0, 1);
  if (grad) detail::check_matrix("x", epi.x, epi.valid, cols, epi.x_off, epi.x_ld, 0, 1);
  for (size_t v : {a_off + k * lda, b_off + br * bc + ldb, c_off + n * ldc, ntn * p.nr * k, epi.x_off + n * epi.x_ld})
    if (v >= (size_t(1) << 32)) return false;
  const size_t chunks = div_up(m, p.rows);
  if (epi.part->floats() < slots * cols * chunks) *epi.part = Buffer(rt, slots * cols * chunks * sizeof(float));
  epi.chunks = chunks;
  const std::string defines = p.defines(Trans::kNo, tb);
  const std::string epi_defines = defines + " -DGEMM_EPI=" + std::to_string(grad ? 2 : 1);
  using u32 = cl_uint;
  const cl_mem packed = detail::pack_b_cpu(rt, p, defines, n, k, b, b_off, ldb, 0, 1);
  cl_kernel km = rt.kernel("gemm_cpu_epi", "skirt_gemm_cpu", epi_defines);
  const u32 off_or0[3] = {u32(std::max<long>(epi.g_off, 0)), u32(std::max<long>(epi.be_off, 0)),
                          u32(std::max<long>(epi.bias_off, 0))};
  set_args(km, u32(m), u32(n), u32(k), u32(p.rows), 1.f, a, u32(a_off), u32(lda), u32(0), packed, beta, c, u32(c_off),
           u32(ldc), u32(0), LocalMem{p.kc * p.mr() * sizeof(float)}, u32(epi.valid), u32(epi.col0), u32(cols),
           LocalMem{slots * cols * sizeof(float)}, *epi.part, rt.or_dummy(epi.x), u32(epi.x_off), u32(epi.x_ld),
           rt.or_dummy(epi.stats), rt.or_dummy(epi.params), off_or0[0], off_or0[1], cl_int{epi.g_off >= 0}, off_or0[2],
           cl_int{epi.bias_off >= 0}, cl_int{epi.act}, epi.p0, epi.p1);
  launch2d(rt, km, chunks, 1, 1, 1);
  return true;
}

}  // namespace skirt
