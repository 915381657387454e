// ops.cpp: host launchers for kernels/nn_elementwise.cl.
#include "nn/ops.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr const char* kProg = "nn_elementwise";
// Local size of the 2-D elementwise launches (columns x rows).
constexpr size_t kL0 = 256, kL1 = 16;

void same_shape(const PointView& a, const PointView& b, const char* what) {
  require(a.c == b.c && a.n == b.n, ErrorCode::kInvalidSize,
          std::string(what) + ": shapes " + std::to_string(a.c) + "x" + std::to_string(a.n) + " and " +
              std::to_string(b.c) + "x" + std::to_string(b.n) + " differ");
}
}  // namespace

ReductionChunks reduction_chunks(size_t n) {
  const size_t want = std::max<size_t>(1, std::min<size_t>(256, n / 2048));
  const size_t chunk = round_up(div_up(n, want), 16);
  return {div_up(n, chunk), chunk};
}

void launch_vec16(Runtime& rt, cl_kernel k, size_t n, size_t rows) {
  const size_t groups = div_up(n, 16);
  launch2d(rt, k, groups, rows, std::min<size_t>(16, round_up(groups, 4)), 1);
}

cl_uint u32(size_t v) {
  require(v <= 0xffffffffu, ErrorCode::kInvalidSize, "nn: size " + std::to_string(v) + " exceeds 32 bits");
  return static_cast<cl_uint>(v);
}

void bias_add(Runtime& rt, const PointView& y, cl_mem params, size_t b_off) {
  if (!y.n || !y.c) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_bias_add");
  set_args(k, y.mem, u32(y.off), u32(y.ld), params, u32(b_off), u32(y.n), u32(y.c));
  launch2d(rt, k, y.n, y.c, kL0, kL1);
}

void bias_grad(Runtime& rt, const PointView& dy, cl_mem grads, size_t g_off) {
  if (!dy.c || !dy.n) return;
  const ReductionChunks rc = reduction_chunks(dy.n);
  Buffer& part = rt.scratch(kScratchRowPartials, rc.count * dy.c * sizeof(float));
  cl_kernel k = rt.kernel(kProg, "skirt_nn_row_partial");
  set_args(k, dy.mem, u32(dy.off), u32(dy.ld), u32(dy.n), u32(dy.c), u32(rc.count), u32(rc.chunk), part);
  launch2d(rt, k, rc.count, dy.c, 1, 1);
  cl_kernel kf = rt.kernel(kProg, "skirt_nn_row_finish");
  set_args(kf, part, u32(dy.c), u32(rc.count), grads, u32(g_off));
  launch1d(rt, kf, dy.c, 64);
}

void act_forward(Runtime& rt, const Activation& a, const PointView& x, const PointView& y) {
  same_shape(x, y, "act_forward");
  if (!x.n || !x.c) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_act_forward");
  set_args(k, static_cast<cl_int>(a.kind), a.p0, a.p1, x.mem, u32(x.off), u32(x.ld), y.mem, u32(y.off), u32(y.ld),
           u32(x.n), u32(x.c));
  launch_vec16(rt, k, x.n, x.c);
}

void act_backward(Runtime& rt, const Activation& a, const PointView& x, const PointView& dy, const PointView& dx,
                  bool accumulate) {
  same_shape(x, dy, "act_backward");
  same_shape(x, dx, "act_backward");
  if (!x.n || !x.c) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_act_backward");
  set_args(k, static_cast<cl_int>(a.kind), a.p0, a.p1, x.mem, u32(x.off), u32(x.ld), dy.mem, u32(dy.off), u32(dy.ld),
           dx.mem, u32(dx.off), u32(dx.ld), u32(x.n), u32(x.c), static_cast<cl_int>(accumulate));
  launch_vec16(rt, k, x.n, x.c);
}

void copy_rows(Runtime& rt, const PointView& src, const PointView& dst, bool accumulate) {
  same_shape(src, dst, "copy_rows");
  if (!src.n || !src.c) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_copy_rows");
  set_args(k, src.mem, u32(src.off), u32(src.ld), dst.mem, u32(dst.off), u32(dst.ld), u32(src.n), u32(src.c),
           static_cast<cl_int>(accumulate));
  launch2d(rt, k, src.n, src.c, kL0, kL1);
}

void scale_cols(Runtime& rt, const PointView& x, const PointView& s) {
  require(s.c >= 1 && s.n == x.n, ErrorCode::kInvalidSize, "scale_cols: the factors must be one row per point");
  if (!x.n || !x.c) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_scale_cols");
  set_args(k, x.mem, u32(x.off), u32(x.ld), s.mem, u32(s.off), u32(x.n), u32(x.c));
  launch2d(rt, k, x.n, x.c, kL0, kL1);
}

size_t pe_channels(size_t d, size_t nfreq) { return d * (1 + 2 * nfreq); }

void pe_forward(Runtime& rt, const PointView& x, const PointView& y, size_t nfreq, bool with_pi) {
  require(y.c == pe_channels(x.c, nfreq) && y.n == x.n, ErrorCode::kInvalidSize,
          "pe_forward: output needs " + std::to_string(pe_channels(x.c, nfreq)) + " rows, has " + std::to_string(y.c));
  if (!x.n) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_pe_forward");
  float scale = with_pi ? static_cast<float>(M_PI) : 1.f;
  set_args(k, x.mem, u32(x.off), u32(x.ld), y.mem, u32(y.off), u32(y.ld), u32(x.n), u32(x.c), u32(nfreq), scale);
  launch2d(rt, k, x.n, x.c, kL0, 1);
}

void pe_backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView& dx, size_t nfreq, bool with_pi,
                 bool accumulate) {
  require(dy.c == pe_channels(x.c, nfreq) && dy.n == x.n, ErrorCode::kInvalidSize, "pe_backward: bad dy shape");
  same_shape(x, dx, "pe_backward");
  if (!x.n) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_pe_backward");
  float scale = with_pi ? static_cast<float>(M_PI) : 1.f;
  set_args(k, x.mem, u32(x.off), u32(x.ld), dy.mem, u32(dy.off), u32(dy.ld), dx.mem, u32(dx.off), u32(dx.ld), u32(x.n),
           u32(x.c), u32(nfreq), scale, static_cast<cl_int>(accumulate));
  launch2d(rt, k, x.n, x.c, kL0, 1);
}

void softmax_forward(Runtime& rt, const PointView& x, const PointView& y) {
  same_shape(x, y, "softmax_forward");
  if (!x.n) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_softmax_forward");
  set_args(k, x.mem, u32(x.off), u32(x.ld), y.mem, u32(y.off), u32(y.ld), u32(x.n), u32(x.c));
  launch1d(rt, k, x.n, 128);
}

void softmax_backward(Runtime& rt, const PointView& y, const PointView& dy, const PointView& dx) {
  same_shape(y, dy, "softmax_backward");
  same_shape(y, dx, "softmax_backward");
  if (!y.n) return;
  cl_kernel k = rt.kernel(kProg, "skirt_nn_softmax_backward");
  set_args(k, y.mem, u32(y.off), u32(y.ld), dy.mem, u32(dy.off), u32(dy.ld), dx.mem, u32(dx.off), u32(dx.ld), u32(y.n),
           u32(y.c));
  launch1d(rt, k, y.n, 128);
}

PointView as_points(const MapView& m, size_t b) { return {m.mem, m.off + b * m.bs, m.c, m.hw(), m.hw()}; }

}  // namespace skirt::nn
