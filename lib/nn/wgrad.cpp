// wgrad.cpp: outer_accumulate (see wgrad.hpp) through transposes + gemm(), or a direct narrow kernel.
#include "nn/wgrad.hpp"

#include <cstring>
#include <string>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr size_t kNarrowMax = 16;
constexpr size_t kFewPoints = 512;

// dst [cols_pad][rows_pad] = transpose of the view's [c][ld], zero outside.
void transpose(Runtime& rt, const PointView& src, cl_mem dst, size_t rows_pad, size_t cols_pad) {
  cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_transpose");
  set_args(k, src.mem, u32(src.off), u32(src.ld), u32(src.c), u32(src.ld), dst, u32(rows_pad), u32(cols_pad));
  launch2d(rt, k, cols_pad, rows_pad, 16, 16);
}
}  // namespace

const char* outer_accumulate_path(size_t r2) { return r2 <= kNarrowMax ? "narrow" : "gemm"; }

void outer_accumulate(Runtime& rt, const PointView& p1, const PointView& p2, cl_mem g, size_t g_off) {
  require(p1.ld == p2.ld && p1.n == p2.n, ErrorCode::kInvalidSize,
          "outer_accumulate: operands of " + std::to_string(p1.n) + " and " + std::to_string(p2.n) + " points");
  const size_t m = p1.ld, r1 = p1.c, r2 = p2.c;
  if (!p1.n || !r1 || !r2) return;
  if (r2 <= kNarrowMax) {
    const std::string out = "-DOUT=" + std::to_string(r2);
    const ReductionChunks rc = reduction_chunks(p1.n);
    Buffer& part = rt.scratch(kScratchRowPartials, rc.count * r1 * r2 * sizeof(float));
    cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_wgrad_narrow_partial", out);
    set_args(k, p1.mem, u32(p1.off), u32(p1.ld), p2.mem, u32(p2.off), u32(p2.ld), u32(p1.n), u32(r1), u32(rc.count),
             u32(rc.chunk), part);
    launch2d(rt, k, rc.count, r1, 1, 1);
    cl_kernel kf = rt.kernel("nn_wgrad", "skirt_nn_wgrad_narrow_finish", out);
    set_args(kf, part, u32(r1), u32(rc.count), g, u32(g_off));
    launch1d(rt, kf, r1 * r2, 64);
    return;
  }
  // Few points (the UNet's inner levels, 16 to 512 pixels): the k-outer driver would run a 4096 x 512
  // product over 16 points on a few work-items, then write it back transposed. A point-major copy of
  // P2 (small at this m) lets the streaming driver add G = P2T * P1 in place instead.
  if (m <= kFewPoints && std::strcmp(gemm_path(rt, Trans::kNo, Trans::kNo, r2, r1, m), "cpu") == 0) {
    const size_t r2p = round_up(r2, 16), mp = round_up(m, 16);
    Buffer& a = rt.scratch(kScratchWgradA, mp * r2p * sizeof(float));
    transpose(rt, p2, a.mem(), r2p, mp);
    gemm(rt, Trans::kNo, Trans::kNo, r2, r1, m, 1.f, a.mem(), 0, r2p, p1.mem, p1.off, p1.ld, 1.f, g, g_off, r2);
    return;
  }
  // Our CPU kernel reads the channel-first operands directly (transposed A in its k-outer driver):
  // G (column-major r2 x r1, i.e. row-major [r1][r2]) += P2 (as A^T) * P1.
  if (std::strcmp(gemm_path(rt, Trans::kYes, Trans::kNo, r2, r1, m), "cpu") == 0) {
    gemm(rt, Trans::kYes, Trans::kNo, r2, r1, m, 1.f, p2.mem, p2.off, p2.ld, p1.mem, p1.off, p1.ld, 1.f, g, g_off, r2);
    return;
  }
  // CLBlast: point-major copies padded to its tile (it would copy to pad otherwise), then its fast form
  // T (r2p x r1p, column-major) = P2T * P1T^T, i.e. T[i][j] = sum_m P1[i][m] P2[j][m], added into G.
  const size_t mp = round_up(m, kGemmPointPad);
  const size_t r1p = round_up(r1, kGemmPointPad), r2p = round_up(r2, kGemmPointPad);
  Buffer& a = rt.scratch(kScratchWgradA, mp * r2p * sizeof(float));
  Buffer& b = rt.scratch(kScratchWgradB, mp * r1p * sizeof(float));
  Buffer& t = rt.scratch(kScratchWgradT, r1p * r2p * sizeof(float));
  transpose(rt, p2, a.mem(), r2p, mp);
  transpose(rt, p1, b.mem(), r1p, mp);
  gemm(rt, Trans::kNo, Trans::kYes, r2p, r1p, mp, 1.f, a.mem(), 0, r2p, b.mem(), 0, r1p, 0.f, t.mem(), 0, r2p);
  cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_add_block");
  set_args(k, t.mem(), u32(r2p), u32(r1), u32(r2), g, u32(g_off));
  launch2d(rt, k, r2, r1, 64, 1);
}

}  // namespace skirt::nn
