// conv.cpp: the UNet's convolutions as GEMMs over the batch's merged pixel axis (im2col / col2im in
// kernels/nn_im2col.cl, the products through gemm() and outer_accumulate), map bias kernels
// (nn_conv.cl) and the upsampling kernels of nn_sample.cl.
#include "nn/conv.hpp"

#include <cmath>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "nn/wgrad.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

namespace {
constexpr const char* kProg = "nn_conv";
constexpr const char* kIm2col = "nn_im2col";

// The program defines of a conv geometry (kernels/nn_im2col.cl compiles it in).
std::string geometry_defines(const ConvShape& s) {
  return "-DKS=" + std::to_string(s.ks) + " -DST=" + std::to_string(s.st) + " -DPD=" + std::to_string(s.pd);
}

// col [K][ld] = im2col of the conv-input map (scratch slot kScratchConvCol).
cl_mem im2col(Runtime& rt, const ConvShape& s, const MapView& x) {
  Buffer& col = rt.scratch(kScratchConvCol, s.K() * s.ld() * sizeof(float));
  cl_kernel k = rt.kernel(kIm2col, "skirt_nn_im2col", geometry_defines(s));
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(s.hi), u32(s.wi), u32(s.ho), u32(s.wo), u32(s.B), col.mem(),
           u32(s.ld()));
  launch2d(rt, k, s.K(), s.B, 1, 1);
  if (s.ld() > s.P()) {
    cl_kernel kp = rt.kernel(kIm2col, "skirt_nn_im2col_pad");
    set_args(kp, col.mem(), u32(s.P()), u32(s.ld()));
    launch2d(rt, kp, s.ld() - s.P(), s.K(), 64, 1);
  }
  return col.mem();
}

// dst (conv-input map) (+)= col2im(col) (+ bias).
void col2im(Runtime& rt, const ConvShape& s, cl_mem col, const MapView& dst, bool acc, cl_mem bias, size_t b_off) {
  cl_kernel k = rt.kernel(kIm2col, "skirt_nn_col2im", geometry_defines(s));
  set_args(k, col, u32(s.ld()), u32(s.ho), u32(s.wo), dst.mem, u32(dst.off), u32(dst.bs), u32(s.c_in), u32(s.hi),
           u32(s.wi), u32(s.B), cl_int{acc}, rt.or_dummy(bias), u32(b_off), cl_int{bias != nullptr});
  launch3d(rt, k, {s.wi, s.hi, s.c_in}, {std::min<size_t>(64, round_up(s.wi, 8)), 1, 1});
}

// rows [c][ld] = the map's channels over the merged batch, pad columns zero (slot kScratchConvRows).
cl_mem map_to_rows(Runtime& rt, const MapView& m, size_t ld) {
  Buffer& rows = rt.scratch(kScratchConvRows, m.c * ld * sizeof(float));
  cl_kernel k = rt.kernel(kIm2col, "skirt_nn_map_to_rows");
  set_args(k, m.mem, u32(m.off), u32(m.bs), u32(m.hw()), u32(m.b), rows.mem(), u32(ld));
  launch2d(rt, k, m.b + 1, m.c, 1, 1);
  return rows.mem();
}

// m (+)= rows (+ bias).
void rows_to_map(Runtime& rt, cl_mem rows, size_t ld, const MapView& m, bool acc, cl_mem bias, size_t b_off) {
  cl_kernel k = rt.kernel(kIm2col, "skirt_nn_rows_to_map");
  set_args(k, rows, u32(ld), m.mem, u32(m.off), u32(m.bs), u32(m.hw()), u32(m.c), u32(m.b), cl_int{acc},
           rt.or_dummy(bias), u32(b_off), cl_int{bias != nullptr});
  launch3d(rt, k, {m.hw(), m.c, m.b}, {std::min<size_t>(64, round_up(m.hw(), 8)), 1, 1});
}

// The two products of a conv over the merged pixel axis, with W [c_out][K] at w + w_off. Each writes a
// scratch slot its inputs are not in; the in-order queue lets a later call reuse a slot once read.
//   rows_out (ld x c_out) = col (ld x K) * W^T-as-stored   (the conv; slot kScratchConvRows)
cl_mem conv_product(Runtime& rt, const ConvShape& s, cl_mem col, cl_mem w, size_t w_off) {
  Buffer& r = rt.scratch(kScratchConvRows, s.c_out * s.ld() * sizeof(float));
  gemm(rt, Trans::kNo, Trans::kNo, s.ld(), s.c_out, s.K(), 1.f, col, 0, s.ld(), w, w_off, s.K(), 0.f, r.mem(), 0,
       s.ld());
  return r.mem();
}
//   dcol (ld x K) = rows_out (ld x c_out) * W   (its adjoint; slot kScratchConvCol)
cl_mem conv_adjoint_product(Runtime& rt, const ConvShape& s, cl_mem rows, cl_mem w, size_t w_off) {
  Buffer& dcol = rt.scratch(kScratchConvCol, s.K() * s.ld() * sizeof(float));
  gemm(rt, Trans::kNo, Trans::kYes, s.ld(), s.K(), s.c_out, 1.f, rows, 0, s.ld(), w, w_off, s.K(), 0.f, dcol.mem(), 0,
       s.ld());
  return dcol.mem();
}
//   dW[c_out][K] += sum over pixels of rows_out[c_out][p] col[K][p]
void conv_weight_grad(Runtime& rt, const ConvShape& s, cl_mem rows, cl_mem col, cl_mem dw, size_t dw_off) {
  outer_accumulate(rt, PointView{rows, 0, s.c_out, s.P(), s.ld()}, PointView{col, 0, s.K(), s.P(), s.ld()}, dw, dw_off);
}

void map_bias_grad(Runtime& rt, const MapView& dy, cl_mem g, size_t off) {
  cl_kernel k = rt.kernel(kProg, "skirt_nn_map_bias_grad");
  const size_t ls = 64;
  set_args(k, dy.mem, u32(dy.off), u32(dy.bs), u32(dy.hw()), u32(dy.b), g, u32(off), LocalMem{ls * sizeof(float)});
  launch1d(rt, k, dy.c * ls, ls);
}

// Output pixels per frame from which a product writes its map directly (one GEMM per frame, C addressed
// in the map layout); smaller maps merge the batch into one GEMM whose rows are then copied.
constexpr size_t kDirectMinHw = 256;

// dst (s's output map: c_out channels, ho x wo) (+)= col (ld x K) * W-as-stored (+ bias).
void product_to_map(Runtime& rt, const ConvShape& s, cl_mem col, cl_mem w, size_t w_off, const MapView& dst, bool acc,
                    cl_mem bias, size_t b_off) {
  const size_t hw = s.ho * s.wo;
  if (hw < kDirectMinHw || (acc && bias)) {
    rows_to_map(rt, conv_product(rt, s, col, w, w_off), s.ld(), dst, acc, bias, b_off);
    return;
  }
  if (bias) {
    cl_kernel k = rt.kernel(kIm2col, "skirt_nn_map_fill_bias");
    set_args(k, dst.mem, u32(dst.off), u32(dst.bs), u32(hw), u32(s.c_out), u32(s.B), bias, u32(b_off));
    launch3d(rt, k, {hw, s.c_out, s.B}, {std::min<size_t>(64, round_up(hw, 8)), 1, 1});
  }
  gemm(rt, Trans::kNo, Trans::kNo, hw, s.c_out, s.K(), 1.f, col, 0, s.ld(), w, w_off, s.K(), acc || bias ? 1.f : 0.f,
       dst.mem, dst.off, hw, GemmBatch{s.B, hw, 0, dst.bs});
}

// dst[j][i][T-1-t] (+)= src[i][j][t] over R x S x T (T = ks*ks taps).
void flip_weights(Runtime& rt, int ks, cl_mem src, size_t s_off, size_t R, size_t S, cl_mem dst, size_t d_off,
                  bool acc) {
  cl_kernel k = rt.kernel(kIm2col, "skirt_nn_flip_weights", "-DKS=" + std::to_string(ks) + " -DST=1 -DPD=0");
  set_args(k, src, u32(s_off), u32(R), u32(S), dst, u32(d_off), cl_int{acc});
  launch3d(rt, k, {size_t(ks * ks), S, R}, {size_t(ks * ks), std::min<size_t>(S, 16), 1});
}

// A stride-1 conv's backward as one more stride-1 conv: dx = conv(dy, flipped W^T, padding ks-1-pd), so
// one im2col of dy serves both gradients, the data gradient is the forward's product form written
// straight into dx, and the weight gradient dW[co][ci][t] = sum_q x[ci][q] col_dy[co][8-t][q] (for 3x3).
void backward_stride1(Runtime& rt, const ConvShape& s, const MapView& x, const MapView& dy, const MapView* dx, bool acc,
                      ParameterStore& store, size_t w_off, long b_off) {
  const ConvShape f{s.B, s.c_out, s.ho, s.wo, s.c_in, s.hi, s.wi, s.ks, 1, s.ks - 1 - s.pd};
  const size_t T = size_t(s.ks) * s.ks, wn = s.c_out * s.c_in * T;
  cl_mem col = im2col(rt, f, dy);
  Buffer& g = rt.scratch(kScratchConvWgrad, wn * sizeof(float));
  g.fill(rt, 0.f, wn * sizeof(float));
  outer_accumulate(rt, PointView{map_to_rows(rt, x, f.ld()), 0, s.c_in, f.P(), f.ld()},
                   PointView{col, 0, f.K(), f.P(), f.ld()}, g.mem(), 0);
  flip_weights(rt, s.ks, g.mem(), 0, s.c_in, s.c_out, store.grads(), w_off, true);
  if (b_off >= 0) map_bias_grad(rt, dy, store.grads(), size_t(b_off));
  if (!dx) return;
  Buffer& wf = rt.scratch(kScratchConvWeight, wn * sizeof(float));
  flip_weights(rt, s.ks, store.params(), w_off, s.c_out, s.c_in, wf.mem(), 0, false);
  // dx as the forward computes y: packed straight from dy's map where the CPU GEMM kernel runs (the
  // im2col matrix, 9x dy's size, is then read once, by the weight gradient, instead of twice).
  if (f.ho * f.wo >= kDirectMinHw &&
      gemm_implicit_conv(rt, ImplicitConv{dy.mem, dy.off, dy.bs, dy.b, s.c_out, s.ho, s.wo, size_t(s.ks), size_t(f.pd)},
                         s.c_in, wf.mem(), 0, acc ? 1.f : 0.f, dx->mem, dx->off, dx->bs))
    return;
  product_to_map(rt, f, col, wf.mem(), 0, *dx, acc, nullptr, 0);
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

ConvLayer::ConvLayer(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride,
                     int pad, bool bias, size_t fan_in)
    : store_(&store), cin_(cin), cout_(cout), ks_(ks), stride_(stride), pad_(pad), bias_(bias) {
  const size_t wc = cout * cin * ks * ks;
  w_off_ = store.add(name + ".weight", wc);
  if (bias) b_off_ = store.add(name + ".bias", cout);
  init_conv(store, w_off_, wc, b_off_, bias ? cout : 0, fan_in);
}

Conv2d::Conv2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride, int pad,
               bool bias)
    : ConvLayer(store, name, cin, cout, ks, stride, pad, bias, cin * ks * ks) {}

ConvShape Conv2d::shape(const MapView& x) const {
  return {x.b, cin_, x.h, x.w, cout_, out_size(x.h), out_size(x.w), ks_, stride_, pad_};
}

void Conv2d::forward(Runtime& rt, const MapView& x, const MapView& y, bool add_bias) const {
  check_map(x, x.b, cin_, x.h, x.w, "Conv2d::forward input");
  check_map(y, x.b, cout_, out_size(x.h), out_size(x.w), "Conv2d::forward output");
  const ConvShape s = shape(x);
  const bool bias = bias_ && add_bias;
  cl_mem b = bias ? store_->params() : nullptr;
  // Stride-1 convs over larger maps (the UNet's 3x3 up convs) skip the im2col matrix where the CPU GEMM
  // kernel runs: it packs its A blocks from the map (9x the map's size written and read back otherwise).
  if (stride_ == 1 && s.ho * s.wo >= kDirectMinHw &&
      gemm_implicit_conv(rt, ImplicitConv{x.mem, x.off, x.bs, x.b, cin_, x.h, x.w, size_t(ks_), size_t(pad_)}, cout_,
                         store_->params(), w_off_, 0.f, y.mem, y.off, y.bs, b, b_off_))
    return;
  product_to_map(rt, s, im2col(rt, s, x), store_->params(), w_off_, y, false, b, b_off_);
}

void Conv2d::backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx, bool accumulate_dx,
                      bool with_bias) const {
  check_map(dy, x.b, cout_, out_size(x.h), out_size(x.w), "Conv2d::backward dy");
  const ConvShape s = shape(x);
  if (dx) check_map(*dx, x.b, cin_, x.h, x.w, "Conv2d::backward dx");
  const bool bias = bias_ && with_bias;
  if (stride_ == 1 && pad_ <= ks_ - 1) {
    backward_stride1(rt, s, x, dy, dx, accumulate_dx, *store_, w_off_, bias ? long(b_off_) : -1);
    return;
  }
  // dy's rows serve both the weight gradient and the data gradient.
  cl_mem r = map_to_rows(rt, dy, s.ld());
  conv_weight_grad(rt, s, r, im2col(rt, s, x), store_->grads(), w_off_);
  if (bias) map_bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) col2im(rt, s, conv_adjoint_product(rt, s, r, store_->params(), w_off_), *dx, accumulate_dx, nullptr, 0);
}

// torch takes fan_in from weight dim 1, which for a transposed conv is the output channel count.
ConvTranspose2d::ConvTranspose2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks,
                                 int stride, int pad, bool bias)
    : ConvLayer(store, name, cin, cout, ks, stride, pad, bias, cout * ks * ks) {}

ConvShape ConvTranspose2d::shape(const MapView& x) const {
  // Conv semantics: the conv reads y (cout channels, the larger map) and writes x (cin channels).
  return {x.b, cout_, out_size(x.h), out_size(x.w), cin_, x.h, x.w, ks_, stride_, pad_};
}

void ConvTranspose2d::forward(Runtime& rt, const MapView& x, const MapView& y) const {
  check_map(x, x.b, cin_, x.h, x.w, "ConvTranspose2d::forward input");
  check_map(y, x.b, cout_, out_size(x.h), out_size(x.w), "ConvTranspose2d::forward output");
  // The transposed conv is the data-backward of a conv from y to x with the same weight indexing.
  const ConvShape s = shape(x);
  cl_mem dcol = conv_adjoint_product(rt, s, map_to_rows(rt, x, s.ld()), store_->params(), w_off_);
  col2im(rt, s, dcol, y, false, bias_ ? store_->params() : nullptr, b_off_);
}

void ConvTranspose2d::backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx,
                               bool accumulate_dx) const {
  check_map(dy, x.b, cout_, out_size(x.h), out_size(x.w), "ConvTranspose2d::backward dy");
  // In conv semantics the "input" is dy (cout channels) and the "output" is x (cin channels).
  const ConvShape s = shape(x);
  // dy's im2col columns serve both the weight gradient and the data gradient (a conv of dy).
  cl_mem col = im2col(rt, s, dy);
  conv_weight_grad(rt, s, map_to_rows(rt, x, s.ld()), col, store_->grads(), w_off_);
  if (bias_) map_bias_grad(rt, dy, store_->grads(), b_off_);
  if (dx) {
    check_map(*dx, x.b, cin_, x.h, x.w, "ConvTranspose2d::backward dx");
    product_to_map(rt, s, col, store_->params(), w_off_, *dx, accumulate_dx, nullptr, 0);
  }
}

void upsample2_forward(Runtime& rt, const MapView& x, const MapView& y) {
  check_map(y, x.b, x.c, 2 * x.h, 2 * x.w, "upsample2_forward output");
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_upsample2_forward");
  set_args(k, x.mem, u32(x.off), u32(x.bs), u32(x.h), u32(x.w), y.mem, u32(y.off), u32(y.bs), u32(x.c), u32(x.b));
  launch2d(rt, k, y.h, y.c, 1, 1);
}

void upsample2_backward(Runtime& rt, const MapView& dy, const MapView& dx, bool accumulate) {
  check_map(dy, dx.b, dx.c, 2 * dx.h, 2 * dx.w, "upsample2_backward dy");
  cl_kernel k = rt.kernel("nn_sample", "skirt_nn_upsample2_backward");
  set_args(k, dy.mem, u32(dy.off), u32(dy.bs), dx.mem, u32(dx.off), u32(dx.bs), u32(dx.h), u32(dx.w), u32(dx.c),
           u32(dx.b), cl_int{accumulate});
  launch2d(rt, k, dx.h, dx.c, 1, 1);
}

}  // namespace skirt::nn
