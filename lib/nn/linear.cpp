// linear.cpp: Linear forward/backward through gemm() (layouts in runtime/gemm.hpp).
#include "nn/linear.hpp"

#include <cmath>

#include "nn/ops.hpp"
#include "runtime/error.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
WeightGradMode g_wgrad_mode = WeightGradMode::kBlocked;

// Grow-only scratch buffers for the weight-gradient transposes, per runtime and slot.
Buffer& scratch(Runtime& rt, int slot, size_t floats) {
  static Runtime* owner = nullptr;
  static Buffer bufs[3];
  if (owner != &rt) {
    for (auto& b : bufs) b = Buffer();
    owner = &rt;
  }
  Buffer& b = bufs[slot];
  if (b.floats() < floats) b = Buffer(rt, floats * sizeof(float));
  return b;
}

// dst [cols_pad][rows_pad] = transpose of src's [c][ld], zero outside.
void transpose(Runtime& rt, const PointView& src, cl_mem dst, size_t rows_pad, size_t cols_pad) {
  cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_transpose");
  set_args(k, src.mem, u32(src.off), u32(src.ld), u32(src.c), u32(src.ld), dst, u32(rows_pad), u32(cols_pad));
  launch2d(rt, k, cols_pad, rows_pad, 16, 16);
}

// dW[in][out] += sum over all ld columns of x[k][m] dy[o][m] (padding columns are zero).
void weight_grad(Runtime& rt, const PointView& x, const PointView& dy, cl_mem grads, size_t w_off) {
  const size_t m = x.ld, in = x.c, out = dy.c;
  if (out <= 16) {
    cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_wgrad_narrow", "-DOUT=" + std::to_string(out));
    const size_t ls = 256;
    set_args(k, x.mem, u32(x.off), u32(x.ld), dy.mem, u32(dy.off), u32(dy.ld), u32(m), grads, u32(w_off),
             LocalMem{ls * sizeof(float)});
    launch1d(rt, k, in * ls, ls);
    return;
  }
  if (g_wgrad_mode == WeightGradMode::kBlocked && in % 4 == 0 && out % 4 == 0 && m % 8 == 0) {
    const size_t chunk = 8192, split = div_up(m, chunk);
    Buffer& part = scratch(rt, 2, split * in * out);
    cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_wgrad_blocked");
    set_args(k, x.mem, u32(x.off), u32(x.ld), dy.mem, u32(dy.off), u32(dy.ld), u32(chunk), u32(m), u32(in), u32(out),
             part.mem());
    launch3d(rt, k, {out / 4, in / 4, split}, {1, 1, 1});
    cl_kernel ks = rt.kernel("nn_wgrad", "skirt_nn_sum_slices");
    set_args(ks, part.mem(), u32(split), u32(in * out), grads, u32(w_off), u32(in * out));
    launch1d(rt, ks, in * out, 256);
    return;
  }
  if (g_wgrad_mode == WeightGradMode::kTransposeGemm && out % kGemmPointPad == 0) {
    // Fast form: C(o, k) = sum_m dYT(o, m) XT(k, m) with both transposes [m][rows]; the input rows are
    // padded to a multiple of 128 so CLBlast needs no pad copies, the extra rows land in a temporary.
    const size_t kp = round_up(in, kGemmPointPad);
    // Split the point reduction into batches so the GEMM has enough work-groups (an out x kp output
    // alone is only a few 128 x 128 tiles); the partial products are summed into the gradient.
    size_t split = 1;
    while (split < 8 && m / (2 * split) >= 4096) split *= 2;
    const size_t chunk = round_up(div_up(m, split), kGemmPointPad), mp = chunk * split;
    Buffer& xt = scratch(rt, 0, mp * kp);
    Buffer& dyt = scratch(rt, 1, mp * out);
    transpose(rt, x, xt.mem(), kp, mp);
    transpose(rt, dy, dyt.mem(), out, mp);
    Buffer& c = scratch(rt, 2, split * kp * out);
    GemmBatch batch{split, chunk * out, chunk * kp, kp * out};
    gemm(rt, Trans::kNo, Trans::kYes, out, kp, chunk, 1.f, dyt.mem(), 0, out, xt.mem(), 0, kp, 0.f, c.mem(), 0, out,
         batch);
    cl_kernel k = rt.kernel("nn_wgrad", "skirt_nn_sum_slices");
    set_args(k, c.mem(), u32(split), u32(kp * out), grads, u32(w_off), u32(in * out));
    launch1d(rt, k, in * out, 256);
    return;
  }
  // dW (column-major out x in, ld out) += dY^T X.
  gemm(rt, Trans::kYes, Trans::kNo, out, in, m, 1.f, dy.mem, dy.off, dy.ld, x.mem, x.off, x.ld, 1.f, grads, w_off, out);
}
}  // namespace

void set_weight_grad_mode(WeightGradMode m) { g_wgrad_mode = m; }

Linear::Linear(ParameterStore& store, const std::string& name, size_t in_rows, size_t out, LinearInit init,
               const std::vector<std::pair<size_t, size_t>>& pad_rows)
    : store_(&store), in_(in_rows), out_(out) {
  std::vector<char> is_pad(in_rows, 0);
  for (auto [b, e] : pad_rows)
    for (size_t r = b; r < e && r < in_rows; ++r) is_pad[r] = 1;
  size_t fan_in = 0;
  for (char p : is_pad) fan_in += !p;
  w_off_ = store.add(name + ".weight", in_rows * out);
  b_off_ = store.add(name + ".bias", out);
  const float bound = 1.f / std::sqrt(static_cast<float>(std::max<size_t>(1, fan_in)));
  for (size_t r = 0; r < in_rows; ++r) {
    if (is_pad[r]) continue;
    if (init.normal)
      store.init_normal(w_off_ + r * out, out, init.sigma);
    else
      store.init_uniform(w_off_ + r * out, out, bound);
  }
  if (!init.normal) store.init_uniform(b_off_, out, bound);
}

void Linear::forward(Runtime& rt, const PointView& x, const PointView& y, bool add_bias) const {
  require(x.c == in_ && y.c == out_ && x.n == y.n && x.ld == y.ld, ErrorCode::kInvalidSize,
          "Linear::forward: x " + std::to_string(x.c) + "x" + std::to_string(x.n) + ", y " + std::to_string(y.c) + "x" +
              std::to_string(y.n) + " for a " + std::to_string(in_) + "->" + std::to_string(out_) + " layer");
  if (!x.n) return;
  gemm(rt, Trans::kNo, Trans::kYes, x.ld, out_, in_, 1.f, x.mem, x.off, x.ld, store_->params(), w_off_, out_, 0.f,
       y.mem, y.off, y.ld);
  if (add_bias) bias_add(rt, y, store_->params(), b_off_);
}

void Linear::backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView* dx, bool accumulate_dx,
                      bool with_bias) const {
  require(x.c == in_ && dy.c == out_ && x.n == dy.n && x.ld == dy.ld, ErrorCode::kInvalidSize,
          "Linear::backward: shapes do not match the layer");
  if (!x.n) return;
  const size_t m = x.ld;
  // dW (column-major out x in_rows, ld out) += dY^T X, the reduction over points.
  gemm(rt, Trans::kYes, Trans::kNo, out_, in_, m, 1.f, dy.mem, dy.off, dy.ld, x.mem, x.off, x.ld, 1.f, store_->grads(),
       w_off_, out_);
  if (with_bias) bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) {
    require(dx->c == in_ && dx->n == x.n && dx->ld == x.ld, ErrorCode::kInvalidSize, "Linear::backward: dx shape");
    // dX (m x in_rows) = dY (m x out) * W^T, W viewed as column-major out x in_rows.
    gemm(rt, Trans::kNo, Trans::kNo, x.ld, in_, out_, 1.f, dy.mem, dy.off, dy.ld, store_->params(), w_off_, out_,
         accumulate_dx ? 1.f : 0.f, dx->mem, dx->off, dx->ld);
  }
}

}  // namespace skirt::nn
