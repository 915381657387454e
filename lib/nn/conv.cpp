// conv.cpp: host side of kernels/nn_conv.cl and the upsampling kernels of nn_sample.cl.
#include "nn/conv.hpp"

#include <cmath>

#include "nn/ops.hpp"
#include "runtime/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr const char* kProg = "nn_conv";

// The three direct-conv kernels in conv semantics: x (ci channels, hi x wi), y (co channels, ho x wo).
void conv_fwd(Runtime& rt, const MapView& x, cl_mem w, size_t w_off, const MapView& y, int ks, int st, int pd,
              bool acc) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_conv_forward");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.c), u32(x.h), u32(x.w), w, u32(w_off), y.mem, u32(y.off), u32(y.bs),
           u32(y.c), u32(y.h), u32(y.w), u32(x.b), ks, st, pd, cl_int{acc});
  launch3d(rt, k, {y.hw(), y.c, y.b}, {std::min<size_t>(64, round_up(y.hw(), 8)), 1, 1});
}

void conv_bwd_data(Runtime& rt, const MapView& dy, cl_mem w, size_t w_off, const MapView& dx, int ks, int st, int pd,
                   bool acc) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_conv_backward_data");
  set_args(k, dy.mem, u32(dy.off), u32(dy.bs), u32(dy.c), u32(dy.h), u32(dy.w), w, u32(w_off), dx.mem, u32(dx.off),
           u32(dx.bs), u32(dx.c), u32(dx.h), u32(dx.w), u32(dx.b), ks, st, pd, cl_int{acc});
  launch3d(rt, k, {dx.hw(), dx.c, dx.b}, {std::min<size_t>(64, round_up(dx.hw(), 8)), 1, 1});
}

void conv_bwd_weight(Runtime& rt, const MapView& x, const MapView& dy, cl_mem dw, size_t dw_off, int ks, int st,
                     int pd) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_conv_backward_weight");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.c), u32(x.h), u32(x.w), dy.mem, u32(dy.off), u32(dy.bs), u32(dy.c),
           u32(dy.h), u32(dy.w), u32(x.b), dw, u32(dw_off), ks, st, pd);
  const size_t kk = static_cast<size_t>(ks * ks);
  launch3d(rt, k, {kk, x.c, dy.c}, {kk, 1, 1});
}

void map_bias_add(Runtime& rt, const MapView& y, cl_mem p, size_t off) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_map_bias_add");
  set_args(k, y.mem, u32(y.off), u32(y.bs), u32(y.hw()), u32(y.c), u32(y.b), p, u32(off));
  launch3d(rt, k, {y.hw(), y.c, y.b}, {std::min<size_t>(64, round_up(y.hw(), 8)), 1, 1});
}

void map_bias_grad(Runtime& rt, const MapView& dy, cl_mem g, size_t off) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_map_bias_grad");
  const size_t ls = 64;
  set_args(k, dy.mem, u32(dy.off), u32(dy.bs), u32(dy.hw()), u32(dy.b), g, u32(off), LocalMem{ls * sizeof(float)});
  launch1d(rt, k, dy.c * ls, ls);
}

void check_map(const MapView& v, size_t b, size_t c, size_t h, size_t w, const char* what) {
  require(v.b == b && v.c == c && v.h == h && v.w == w, ErrorCode::kInvalidSize,
          std::string(what) + ": map " + std::to_string(v.b) + "x" + std::to_string(v.c) + "x" + std::to_string(v.h) +
              "x" + std::to_string(v.w) + ", expected " + std::to_string(b) + "x" + std::to_string(c) + "x" +
              std::to_string(h) + "x" + std::to_string(w));
}

// PyTorch default init of a conv weight and bias: U(+-1/sqrt(fan_in)).
void init_conv(ParameterStore& s, size_t w_off, size_t w_count, size_t b_off, size_t b_count, size_t fan_in) {
  const float bound = 1.f / std::sqrt(static_cast<float>(fan_in));
  s.init_uniform(w_off, w_count, bound);
  if (b_count) s.init_uniform(b_off, b_count, bound);
}
}  // namespace

Conv2d::Conv2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride, int pad,
               bool bias)
    : store_(&store), cin_(cin), cout_(cout), ks_(ks), stride_(stride), pad_(pad), bias_(bias) {
  const size_t wc = cout * cin * ks * ks;
  w_off_ = store.add(name + ".weight", wc);
  if (bias) b_off_ = store.add(name + ".bias", cout);
  init_conv(store, w_off_, wc, b_off_, bias ? cout : 0, cin * ks * ks);
}

void Conv2d::forward(Runtime& rt, const MapView& x, const MapView& y) const {
  check_map(x, x.b, cin_, x.h, x.w, "Conv2d::forward input");
  check_map(y, x.b, cout_, out_size(x.h), out_size(x.w), "Conv2d::forward output");
  conv_fwd(rt, x, store_->params(), w_off_, y, ks_, stride_, pad_, false);
  if (bias_) map_bias_add(rt, y, store_->params(), b_off_);
}

void Conv2d::backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx, bool accumulate_dx) const {
  check_map(dy, x.b, cout_, out_size(x.h), out_size(x.w), "Conv2d::backward dy");
  conv_bwd_weight(rt, x, dy, store_->grads(), w_off_, ks_, stride_, pad_);
  if (bias_) map_bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) {
    check_map(*dx, x.b, cin_, x.h, x.w, "Conv2d::backward dx");
    conv_bwd_data(rt, dy, store_->params(), w_off_, *dx, ks_, stride_, pad_, accumulate_dx);
  }
}

ConvTranspose2d::ConvTranspose2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks,
                                 int stride, int pad, bool bias)
    : store_(&store), cin_(cin), cout_(cout), ks_(ks), stride_(stride), pad_(pad), bias_(bias) {
  const size_t wc = cin * cout * ks * ks;
  w_off_ = store.add(name + ".weight", wc);
  if (bias) b_off_ = store.add(name + ".bias", cout);
  // torch takes fan_in from weight dim 1, which for a transposed conv is the output channel count.
  init_conv(store, w_off_, wc, b_off_, bias ? cout : 0, cout * ks * ks);
}

void ConvTranspose2d::forward(Runtime& rt, const MapView& x, const MapView& y) const {
  check_map(x, x.b, cin_, x.h, x.w, "ConvTranspose2d::forward input");
  check_map(y, x.b, cout_, out_size(x.h), out_size(x.w), "ConvTranspose2d::forward output");
  // The transposed conv is the data-backward of a conv from y to x with the same weight indexing.
  conv_bwd_data(rt, x, store_->params(), w_off_, y, ks_, stride_, pad_, false);
  if (bias_) map_bias_add(rt, y, store_->params(), b_off_);
}

void ConvTranspose2d::backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx,
                               bool accumulate_dx) const {
  check_map(dy, x.b, cout_, out_size(x.h), out_size(x.w), "ConvTranspose2d::backward dy");
  // In conv semantics the "input" is dy (cout channels) and the "output" is x (cin channels).
  conv_bwd_weight(rt, dy, x, store_->grads(), w_off_, ks_, stride_, pad_);
  if (bias_) map_bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) {
    check_map(*dx, x.b, cin_, x.h, x.w, "ConvTranspose2d::backward dx");
    conv_fwd(rt, dy, store_->params(), w_off_, *dx, ks_, stride_, pad_, accumulate_dx);
  }
}

void upsample2_forward(Runtime& rt, const MapView& x, const MapView& y) {
  check_map(y, x.b, x.c, 2 * x.h, 2 * x.w, "upsample2_forward output");
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_upsample2_forward");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.h), u32(x.w), y.mem, u32(y.off), u32(y.bs), u32(x.c), u32(x.b));
  launch3d(rt, k, {y.hw(), y.c, y.b}, {std::min<size_t>(64, round_up(y.hw(), 8)), 1, 1});
}

void upsample2_backward(Runtime& rt, const MapView& dy, const MapView& dx, bool accumulate) {
  check_map(dy, dx.b, dx.c, 2 * dx.h, 2 * dx.w, "upsample2_backward dy");
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_upsample2_backward");
  set_args(k, dy.mem, u32(dy.off), u32(dy.bs), dx.mem, u32(dx.off), u32(dx.bs), u32(dx.h), u32(dx.w), u32(dx.c),
           u32(dx.b), cl_int{accumulate});
  launch3d(rt, k, {dx.hw(), dx.c, dx.b}, {std::min<size_t>(64, round_up(dx.hw(), 8)), 1, 1});
}

}  // namespace skirt::nn
