// batchnorm.hpp: BatchNorm as torch.nn.BatchNorm1d (over the valid columns of point features, i.e.
// batch x points) and BatchNorm2d (over batch x H x W of NCHW maps), affine or not, with an
// optional activation fused after it and an optional folded-in bias of the preceding layer.
// Training: batch statistics (biased variance to normalise, unbiased for the running variance,
// momentum 0.1, eps 1e-5); eval: running statistics. gamma/beta live in the ParameterStore, the
// running mean/var in its state buffer (initialised to 0 and 1).
#pragma once

#include <string>

#include "nn/ops.hpp"
#include "nn/params.hpp"
#include "nn/tensor.hpp"

namespace skirt::nn {

class BatchNorm {
 public:
  BatchNorm(ParameterStore& store, const std::string& name, size_t channels, bool affine, float momentum = 0.1f,
            float eps = 1e-5f);

  // y = act(BN(x + bias)); bias_off >= 0 names a per-channel bias in the store's params that the
  // previous layer neither adds nor differentiates: the BN owns it (in training it cancels but enters
  // the running mean). y may be x.
  void forward(Runtime& rt, const PointView& x, const PointView& y, bool training, const Activation& act = {},
               long bias_off = -1);
  // dx = d/dx of the forward (x is the forward's input, dy the gradient at its output); grads of gamma,
  // beta and a folded-in bias accumulate into the store (the bias's is zero in training: left as it is).
  // dx may be dy.
  void backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView& dx, bool training,
                const Activation& act = {}, long bias_off = -1);

  // BatchNorm2d on maps.
  void forward(Runtime& rt, const MapView& x, const MapView& y, bool training, const Activation& act = {},
               long bias_off = -1);
  void backward(Runtime& rt, const MapView& x, const MapView& dy, const MapView& dx, bool training,
                const Activation& act = {}, long bias_off = -1);

  size_t channels() const { return c_; }
  size_t running_mean_offset() const { return rm_off_; }
  size_t running_var_offset() const { return rv_off_; }

  // Strided layout of one tensor: channel c, batch b, element i at off + b*bs + c*cs + i.
  struct Layout {
    cl_mem mem;
    size_t off, bs, cs;
  };

 private:
  void forward_impl(Runtime& rt, const Layout& x, const Layout& y, size_t L, size_t B, bool training,
                    const Activation& act, long bias_off);
  void backward_impl(Runtime& rt, const Layout& x, const Layout& dy, const Layout& dx, size_t L, size_t B,
                     bool training, const Activation& act, long bias_off);

  ParameterStore* store_;
  size_t c_;
  bool affine_;
  float momentum_, eps_;
  size_t g_off_ = 0, b_off_ = 0, rm_off_ = 0, rv_off_ = 0;
  Buffer stats_, red_, part_;  // [mean | rstd] of the last forward, [sum dz | sum dz*xhat] of the last backward
};

}  // namespace skirt::nn
