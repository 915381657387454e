// lbs_net.hpp: SkiRT's LBS network (LBS_Net_Scanimate, method.md §2): input = cat(NeRF-PE of the
// query UV (include-input, sin/cos(2^k u), k < 6, no pi: 26 rows), z_fine (64)) = 90 rows, then
// 1x1 convs 90 -> 256 -> 256 -> [cat(h2, input)] -> 256 -> J with LeakyReLU(0.01) after all but the
// last, softmax over joints; init N(0, 0.02) with zero bias. With `prior` on, a fixed per-point row of
// log-weights [J][ld] (filled by the caller, e.g. log of the pre-diffused field) is added to the logits
// before the softmax, so the network predicts a correction of those weights rather than the weights.
// With `pin` as well, the network's logits are scaled per point by a freedom row m in [0, 1] before
// the prior is added: m = 0 pins a point to the prior's weights, m = 1 leaves the network free.
// Layout: one buffer [W + in_pad][ld]: rows [0, W) receive h2, rows [W, W + in_pad) are the input
// (PE rows then code rows, then zero padding up to a multiple of 16), so the skip concat is free.
#pragma once

#include <memory>

#include "nn/linear.hpp"
#include "nn/ops.hpp"

namespace skirt::nn {

struct LbsNetConfig {
  size_t uv_dims = 2, pe_freqs = 6;
  bool pe_pi = false;
  size_t code_channels = 64;
  size_t width = 256;
  size_t joints = 22;
  float slope = 0.01f;
  float init_sigma = 0.02f;
  bool prior = false;
  bool pin = false;  // needs prior
};

class LbsNet {
 public:
  LbsNet(ParameterStore& store, const LbsNetConfig& cfg, const std::string& name = "lbs_net");
  void resize(Runtime& rt, size_t n);
  // Inputs to fill before forward(): the query UVs [uv_dims][ld] and the codes [code_channels][ld].
  PointView uv() const { return uv_.view(); }
  PointView code() const { return cat_.rows(cfg_.width + pe_rows_, cfg_.code_channels); }
  // The prior log-weights [J][ld] added to the logits (only with cfg.prior); constant in backward.
  PointView prior() const;
  // The per-point freedom [1][ld] multiplying the network's logits (only with cfg.pin); constant.
  PointView freedom() const;
  void forward(Runtime& rt);
  PointView weights() const { return w_.view(); }  // [J][ld], softmax over rows
  // d_weights [J][ld] -> parameter grads (accumulated) and, with input_grad, the gradient at code()
  // (overwritten; without it code_grad() holds only part of it: skip the first layer's dx GEMM).
  void backward(Runtime& rt, const PointView& d_weights, bool input_grad = true);
  PointView code_grad() const { return dcat_.rows(cfg_.width + pe_rows_, cfg_.code_channels); }
  size_t input_rows() const { return in_pad_; }
  // Forward multiply-add FLOPs per point of all GEMMs.
  size_t gemm_flops_per_point() const {
    return l1_->flops_per_point() + l2_->flops_per_point() + l3_->flops_per_point() + l4_->flops_per_point();
  }

 private:
  LbsNetConfig cfg_;
  size_t pe_rows_, in_pad_;
  Activation act_;
  std::unique_ptr<Linear> l1_, l2_, l3_, l4_;
  size_t n_ = 0;
  PointTensor uv_, cat_, y1_, h1_, y2_, y3_, h3_, w_, prior_, freedom_;
  PointTensor dcat_, da_, db_, dlogit_;
};

}  // namespace skirt::nn
