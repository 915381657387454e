// batchnorm.cpp: host side of kernels/nn_batchnorm.cl.
#include "nn/batchnorm.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr const char* kProg = "nn_batchnorm";
constexpr size_t kApplyRun = 8;  // float16 groups per work-item of skirt_nn_bn_apply (BN_RUN)
// Chunks per channel of the two-pass reductions (the kernels split the batch x L elements into P ranges).
size_t partial_count(size_t count) { return reduction_chunks(count).count; }
}  // namespace

BatchNorm::BatchNorm(ParameterStore& store, const std::string& name, size_t channels, bool affine, float momentum,
                     float eps)
    : store_(&store), c_(channels), affine_(affine), momentum_(momentum), eps_(eps) {
  if (affine) {
    g_off_ = store.add(name + ".weight", channels);
    b_off_ = store.add(name + ".bias", channels);
    for (size_t i = 0; i < channels; ++i) store.host(g_off_)[i] = 1.f;
  }
  rm_off_ = store.add_state(name + ".running_mean", channels, 0.f);
  rv_off_ = store.add_state(name + ".running_var", channels, 1.f);
}

void BatchNorm::forward(Runtime& rt, const PointView& x, const PointView& y, bool training, const Activation& act,
                        long bias_off) {
  require(x.c == c_ && y.c == c_ && x.n == y.n, ErrorCode::kInvalidSize, "BatchNorm::forward: channel count");
  forward_impl(rt, {x.mem, x.off, 0, x.ld}, {y.mem, y.off, 0, y.ld}, x.n, 1, training, act, bias_off);
}

void BatchNorm::backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView& dx, bool training,
                         const Activation& act, long bias_off) {
  require(x.c == c_ && dy.c == c_ && dx.c == c_ && x.n == dy.n && x.n == dx.n, ErrorCode::kInvalidSize,
          "BatchNorm::backward: shapes");
  backward_impl(rt, {x.mem, x.off, 0, x.ld}, {dy.mem, dy.off, 0, dy.ld}, {dx.mem, dx.off, 0, dx.ld}, x.n, 1, training,
                act, bias_off);
}

void BatchNorm::forward(Runtime& rt, const MapView& x, const MapView& y, bool training, const Activation& act,
                        long bias_off) {
  require(x.c == c_ && y.c == c_ && x.b == y.b && x.hw() == y.hw(), ErrorCode::kInvalidSize,
          "BatchNorm2d::forward: shapes");
  forward_impl(rt, {x.mem, x.off, x.bs, x.hw()}, {y.mem, y.off, y.bs, y.hw()}, x.hw(), x.b, training, act, bias_off);
}

void BatchNorm::backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView& dx, bool training,
                         const Activation& act, long bias_off) {
  require(x.c == c_ && dy.c == c_ && dx.c == c_ && x.b == dy.b && x.hw() == dy.hw(), ErrorCode::kInvalidSize,
          "BatchNorm2d::backward: shapes");
  backward_impl(rt, {x.mem, x.off, x.bs, x.hw()}, {dy.mem, dy.off, dy.bs, dy.hw()}, {dx.mem, dx.off, dx.bs, dx.hw()},
                x.hw(), x.b, training, act, bias_off);
}

void BatchNorm::forward_impl(Runtime& rt, const Layout& x, const Layout& y, size_t L, size_t B, bool training,
                             const Activation& act, long bias_off) {
  require(!training || L * B > 0, ErrorCode::kInvalidSize, "BatchNorm: no elements to normalise");
  if (!stats_) stats_ = Buffer(rt, 2 * c_ * sizeof(float));
  if (!red_) red_ = Buffer(rt, 2 * c_ * sizeof(float));
  if (L * B == 0) return;
  const cl_int has_bias = bias_off >= 0;
  const cl_uint boff = has_bias ? u32(bias_off) : 0;
  if (training) {
    const size_t P = partial_count(L * B);
    if (part_.floats() < 2 * P * c_) part_ = Buffer(rt, 2 * P * c_ * sizeof(float));
    cl_kernel kp = rt.kernel(kProg, "skirt_nn_bn_partial");
    set_args(kp, x.mem, u32(x.off), u32(x.bs), u32(x.cs), u32(L), u32(B), u32(c_), u32(P), part_);
    launch2d(rt, kp, P, c_, 1, 1);
    cl_kernel k = rt.kernel(kProg, "skirt_nn_bn_stats");
    set_args(k, x.mem, u32(x.off), u32(x.cs), u32(L), u32(B), u32(c_), u32(P), part_, store_->params(), boff, has_bias,
             stats_, store_->state(), u32(rm_off_), u32(rv_off_), cl_int{1}, momentum_, eps_);
    launch1d(rt, k, c_, 64);
  } else {
    cl_kernel k = rt.kernel(kProg, "skirt_nn_bn_eval_stats");
    set_args(k, store_->state(), u32(rm_off_), u32(rv_off_), stats_, u32(c_), eps_);
    launch1d(rt, k, c_, 64);
  }
  cl_kernel k = rt.kernel(kProg, "skirt_nn_bn_apply");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.cs), y.mem, u32(y.off), u32(y.bs), u32(y.cs), u32(L), u32(c_), u32(B),
           store_->params(), boff, has_bias, stats_, store_->params(), u32(g_off_), u32(b_off_), cl_int{affine_},
           static_cast<cl_int>(act.kind), act.p0, act.p1);
  launch3d(rt, k, {div_up(L, 16 * kApplyRun), c_, B},
           {std::min<size_t>(16, round_up(div_up(L, 16 * kApplyRun), 4)), 1, 1});
}

void BatchNorm::backward_impl(Runtime& rt, const Layout& x, const Layout& dy, const Layout& dx, size_t L, size_t B,
                              bool training, const Activation& act, long bias_off) {
  require(static_cast<bool>(stats_), ErrorCode::kInvalidArgument, "BatchNorm::backward before forward");
  if (L * B == 0) return;
  const cl_int has_bias = bias_off >= 0;
  const cl_uint boff = has_bias ? u32(bias_off) : 0;
  // The channel sums are needed for the training-mode correction and for gamma/beta gradients.
  const size_t P = partial_count(L * B);
  if (part_.floats() < 2 * P * c_) part_ = Buffer(rt, 2 * P * c_ * sizeof(float));
  // With an activation, the partial pass stores dz = dy * act'(z) into dx and the apply pass reads it
  // back as an activation-free gradient: act' (an exp and a division per element) is evaluated once.
  const bool write_dz = act.kind != ActKind::kNone;
  cl_kernel kp = rt.kernel(kProg, "skirt_nn_bn_grad_partial");
  set_args(kp, x.mem, u32(x.off), u32(x.bs), u32(x.cs), dy.mem, u32(dy.off), u32(dy.bs), u32(dy.cs), u32(L), u32(B),
           u32(c_), u32(P), store_->params(), boff, has_bias, stats_, store_->params(), u32(g_off_), u32(b_off_),
           cl_int{affine_}, static_cast<cl_int>(act.kind), act.p0, act.p1, part_, dx.mem, u32(dx.off), u32(dx.bs),
           u32(dx.cs), cl_int{write_dz});
  launch2d(rt, kp, P, c_, 1, 1);
  const Layout& g = write_dz ? dx : dy;
  const Activation apply_act = write_dz ? Activation::none() : act;
  cl_kernel ks = rt.kernel(kProg, "skirt_nn_bn_grad_stats");
  set_args(ks, u32(c_), u32(P), part_, red_, cl_int{affine_}, store_->grads(), u32(g_off_), u32(b_off_),
           store_->params(), stats_, boff, cl_int{has_bias && !training});
  launch1d(rt, ks, c_, 64);
  cl_kernel k = rt.kernel(kProg, "skirt_nn_bn_apply_backward");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.cs), g.mem, u32(g.off), u32(g.bs), u32(g.cs), dx.mem, u32(dx.off),
           u32(dx.bs), u32(dx.cs), u32(L), u32(c_), u32(B), store_->params(), boff, has_bias, stats_, store_->params(),
           u32(g_off_), u32(b_off_), cl_int{affine_}, static_cast<cl_int>(apply_act.kind), apply_act.p0, apply_act.p1,
           red_, cl_int{training});
  launch3d(rt, k, {div_up(L, 16), c_, B}, {std::min<size_t>(16, round_up(div_up(L, 16), 4)), 1, 1});
}

}  // namespace skirt::nn
