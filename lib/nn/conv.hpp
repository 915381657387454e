// conv.hpp: the UNet's map layers on NCHW views: Conv2d (square kernel, stride, zero padding,
// optional bias) and ConvTranspose2d, forward and backward, with PyTorch's weight layouts
// ([out][in][k][k] and [in][out][k][k]) and default init (U(+-1/sqrt(fan_in)), fan_in from dim 1 as
// torch computes it), as im2col/col2im + GEMM over the batch's merged pixels; and bilinear x2
// upsampling (nn.Upsample(scale_factor=2, mode='bilinear'), align_corners=False, nn_sample.cl).
#pragma once

#include <string>

#include "nn/params.hpp"
#include "nn/tensor.hpp"

namespace skirt::nn {

// One conv in conv semantics: `in` (c_in channels, the map im2col reads and col2im writes) -> `out`
// (c_out channels); P = B*ho*wo output pixels of the merged batch, padded to ld columns for the GEMM.
// A ConvTranspose2d is the conv from its output back to its input.
struct ConvShape {
  size_t B, c_in, hi, wi, c_out, ho, wo;
  int ks, st, pd;
  size_t K() const { return c_in * ks * ks; }
  size_t P() const { return B * ho * wo; }
  // Small maps (the UNet's inner levels: 4 to 64 pixels) pad to 16 only: the CPU GEMM takes any ld,
  // and 128 would multiply their weight-gradient work by up to 32.
  size_t ld() const { return P() < kGemmPointPad ? round_up(P(), 16) : round_up(P(), kGemmPointPad); }
};

// What Conv2d and ConvTranspose2d share: their sizes and their parameters in the store (a weight of
// cin * cout * ks^2 floats, an optional bias of cout), initialised as torch does from `fan_in`.
class ConvLayer {
 public:
  // Multiply-add FLOPs at the smaller map's size (a Conv2d's output, a ConvTranspose2d's input).
  size_t flops(size_t batch, size_t h, size_t w) const { return 2 * batch * h * w * cout_ * cin_ * ks_ * ks_; }
  size_t weight_offset() const { return w_off_; }

 protected:
  ConvLayer(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride, int pad,
            bool bias, size_t fan_in);
  ParameterStore* store_;
  size_t cin_, cout_;
  int ks_, stride_, pad_;
  bool bias_;
  size_t w_off_ = 0, b_off_ = 0;
};

class Conv2d : public ConvLayer {
 public:
  Conv2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride, int pad,
         bool bias);
  size_t out_size(size_t in) const { return (in + 2 * pad_ - ks_) / stride_ + 1; }
  // With add_bias false a bias is left to the caller (a following BatchNorm folds it into its mean).
  void forward(Runtime& rt, const MapView& x, const MapView& y, bool add_bias = true) const;
  // Weight (and, with with_bias, bias) gradients accumulate into the store; dx (+)= when given.
  void backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx, bool accumulate_dx = false,
                bool with_bias = true) const;
  long bias_offset() const { return bias_ ? long(b_off_) : -1; }  // -1: no bias
  ConvShape shape(const MapView& x) const;
};

class ConvTranspose2d : public ConvLayer {
 public:
  ConvTranspose2d(ParameterStore& store, const std::string& name, size_t cin, size_t cout, int ks, int stride, int pad,
                  bool bias);
  size_t out_size(size_t in) const { return (in - 1) * stride_ - 2 * pad_ + ks_; }
  void forward(Runtime& rt, const MapView& x, const MapView& y) const;
  void backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView* dx, bool accumulate_dx = false) const;
  ConvShape shape(const MapView& x) const;
};

// y (2H x 2W) = bilinear x2 upsampling of x; backward: dx (+)= adjoint of it applied to dy.
void upsample2_forward(Runtime& rt, const MapView& x, const MapView& y);
void upsample2_backward(Runtime& rt, const MapView& dy, const MapView& dx, bool accumulate = false);

}  // namespace skirt::nn
