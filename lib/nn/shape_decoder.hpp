// shape_decoder.hpp: ShapeDecoderDeep of SkiRT/POP (method.md §2): eight 1x1-conv layers of width W,
// layers 1-5 shared, layer 5 reading cat([input, h4]); a coordinate head (6, 7, conv8 -> 3) and a
// normal head branching from h5 (6N, 7N, conv8N -> 3). Hidden layers are conv -> BatchNorm1d ->
// Softplus(beta, threshold); outputs are linear; PyTorch default init.
// Layout: the decoder owns a buffer [in_pad + W][ld] whose first in_pad rows are its input (callers
// write features there, e.g. with grid sampling; rows in..in_pad stay zero) and whose last W rows
// receive h4, so the skip concatenation costs nothing. Each hidden layer keeps its GEMM output
// (pre-BN, bias folded into BN) and its activation for the backward pass.
#pragma once

#include <memory>
#include <vector>

#include "nn/batchnorm.hpp"
#include "nn/linear.hpp"

namespace skirt::nn {

struct ShapeDecoderConfig {
  size_t in_channels = 133;  // SkiRT fine: 64 pose + 64 geometry + 2 uv + 3 normal
  size_t width = 256;
  size_t out_channels = 3;
  float softplus_beta = 100.f, softplus_threshold = 20.f;
};

class ShapeDecoder {
 public:
  ShapeDecoder(ParameterStore& store, const ShapeDecoderConfig& cfg, const std::string& name = "shape_decoder");
  const ShapeDecoderConfig& config() const { return cfg_; }
  size_t input_rows() const { return in_pad_; }  // in_channels rounded up to 16

  // (Re)allocates the activations for n merged points (zero-filled); a no-op when n is unchanged.
  void resize(Runtime& rt, size_t n);
  size_t points() const { return n_; }

  // The input rows [in_pad][ld] to fill before forward().
  PointView input() const { return cat5_.rows(0, in_pad_); }
  void forward(Runtime& rt, bool training);
  PointView coord() const { return out_.view(); }
  PointView normal() const { return out_n_.view(); }

  // Gradients at the two outputs ([out][ld], zero padding columns) -> parameter gradients (accumulated)
  // and, with input_grad, the gradient at input() (overwritten), read back with input_grad().
  void backward(Runtime& rt, const PointView& d_coord, const PointView& d_normal, bool input_grad);
  PointView input_grad() const { return dcat5_.rows(0, in_pad_); }

  // Forward multiply-add FLOPs per point of all GEMMs (2 * sum in_rows * out).
  size_t gemm_flops_per_point() const;

 private:
  struct Hidden {
    std::unique_ptr<Linear> lin;
    std::unique_ptr<BatchNorm> bn;
    PointTensor y, h;  // GEMM output (pre-BN) and activation
  };
  void hidden_forward(Runtime& rt, Hidden& l, const PointView& x, const PointView& h, bool training);
  // dh (gradient at the activation) -> dy (gradient at the GEMM output; may be dh), then parameter
  // grads and dx.
  void hidden_backward(Runtime& rt, Hidden& l, const PointView& x, const PointView& dh, const PointView& dy,
                       const PointView* dx, bool accumulate_dx, bool training);

  ShapeDecoderConfig cfg_;
  size_t in_pad_;
  Activation act_;
  std::vector<Hidden> hid_;  // 0-4: layers 1-5, 5-6: layers 6-7, 7-8: layers 6N-7N
  std::unique_ptr<Linear> out_lin_, out_lin_n_;
  size_t n_ = 0;
  bool training_ = true;
  PointTensor cat5_, out_, out_n_;
  PointTensor dcat5_, dh5_, scratch_a_, scratch_b_;
};

}  // namespace skirt::nn
