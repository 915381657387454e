// gemm_conv.cpp: gemm_implicit_conv, the CPU GEMM kernel over a stride-1 convolution's implicit im2col
// (skirt_gemm_cpu_conv in kernels/gemm_cpu.cl): the A blocks are packed from the input map itself.
#include <cstring>
#include <string>

#include "base/error.hpp"
#include "runtime/gemm.hpp"
#include "runtime/gemm_cpu_plan.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

bool gemm_implicit_conv(Runtime& rt, const ImplicitConv& cv, size_t n, cl_mem w, size_t w_off, float beta, cl_mem c,
                        size_t c_off, size_t c_zs, cl_mem bias, size_t b_off) {
  require(
      cv.ks >= 1 && cv.hi + 2 * cv.pd >= cv.ks && cv.wi + 2 * cv.pd >= cv.ks && cv.batch > 0 && cv.c_in > 0 && n > 0,
      ErrorCode::kInvalidSize, "gemm_implicit_conv: empty or inconsistent conv geometry");
  const size_t ho = cv.hi + 2 * cv.pd - cv.ks + 1, wo = cv.wi + 2 * cv.pd - cv.ks + 1, m = ho * wo;
  const size_t k = cv.c_in * cv.ks * cv.ks;
  if (std::strcmp(gemm_path(rt, Trans::kNo, Trans::kNo, m, n, k), "cpu") != 0) return false;
  const size_t local = detail::local_floats(rt.info());
  const detail::CpuPlan p = detail::cpu_plan(rt.info(), local, m, n, k, cv.batch);
  if (p.kouter || !detail::cpu_plan_fits(p, local)) return false;
  const size_t ntn = div_up(n, p.nr);
  // The operands as gemm() checks them: x's frames as a (c_in*hi*wi) x 1 matrix per frame, W, C.
  detail::check_matrix("x", cv.x, cv.c_in * cv.hi * cv.wi, 1, cv.x_off, cv.c_in * cv.hi * cv.wi, cv.x_bs, cv.batch);
  detail::check_matrix("W", w, k, n, w_off, k, 0, 1);
  detail::check_matrix("C", c, m, n, c_off, m, c_zs, cv.batch);
  if (bias) detail::check_matrix("bias", bias, n, 1, b_off, n, 0, 1);
  for (size_t v : {cv.x_off + (cv.batch - 1) * cv.x_bs + cv.c_in * cv.hi * cv.wi, c_off + (cv.batch - 1) * c_zs + m * n,
                   w_off + k * n, ntn * p.nr * k})
    if (v >= (size_t(1) << 32)) return false;
  const std::string defines = p.defines(Trans::kNo, Trans::kNo) + " -DCONV_KS=" + std::to_string(cv.ks);
  using u32 = cl_uint;
  // W is shared by the frames: one packed copy.
  const cl_mem packed = detail::pack_b_cpu(rt, p, defines, n, k, w, w_off, k, 0, 1);
  cl_kernel km = rt.kernel("gemm_cpu", "skirt_gemm_cpu_conv", defines);
  set_args(km, u32(m), u32(n), u32(k), u32(p.rows), cv.x, u32(cv.x_off), u32(cv.x_bs), u32(cv.hi), u32(cv.wi), u32(wo),
           cl_int(cv.pd), packed, beta, c, u32(c_off), u32(m), u32(c_zs), rt.or_dummy(bias), u32(b_off),
           cl_int{bias != nullptr}, LocalMem{p.kc * p.mr() * sizeof(float)});
  launch2d(rt, km, div_up(m, p.rows), cv.batch, 1, 1);
  return true;
}

}  // namespace skirt
