// linear.cpp: Linear forward/backward through gemm() (layouts in runtime/gemm.hpp); the weight
// gradient through outer_accumulate (nn/wgrad.hpp).
#include "nn/linear.hpp"

#include <cmath>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "nn/wgrad.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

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
  // dW[in][out] += sum over points of x[in][m] dy[out][m].
  outer_accumulate(rt, x, dy, store_->grads(), w_off_);
  if (with_bias) bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) {
    require(dx->c == in_ && dx->n == x.n && dx->ld == x.ld, ErrorCode::kInvalidSize, "Linear::backward: dx shape");
    // dX (m x in_rows) = dY (m x out) * W^T, W viewed as column-major out x in_rows.
    gemm(rt, Trans::kNo, Trans::kNo, x.ld, in_, out_, 1.f, dy.mem, dy.off, dy.ld, store_->params(), w_off_, out_,
         accumulate_dx ? 1.f : 0.f, dx->mem, dx->off, dx->ld);
  }
}

}  // namespace skirt::nn
