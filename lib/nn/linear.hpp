// linear.hpp: Linear, the reference's 1x1 Conv1d over points: Y[out][ld] = W^T X + b on channel-first
// features through the library GEMM. Weights are stored W[in_rows][out] (the GEMM's fast layout;
// the transpose of PyTorch's [out][in][1]) followed by the bias, inside a ParameterStore.
// Input rows that are channel padding (e.g. 133 -> 144) get zero weights, which stay zero in training.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "nn/params.hpp"
#include "nn/tensor.hpp"

namespace skirt::nn {

// Initialisation: PyTorch's default (U(+-1/sqrt(fan_in)) for weight and bias) or N(0, sigma) with zero bias.
struct LinearInit {
  bool normal = false;
  float sigma = 0.f;
  static LinearInit pytorch_default() { return {}; }
  static LinearInit gaussian(float s) { return {true, s}; }
};

class Linear {
 public:
  // in_rows: rows of the input tensor; pad_rows: [begin, end) row ranges that are padding (zero weights,
  // not counted in fan_in).
  Linear(ParameterStore& store, const std::string& name, size_t in_rows, size_t out,
         LinearInit init = LinearInit::pytorch_default(), const std::vector<std::pair<size_t, size_t>>& pad_rows = {});

  // y = W^T x (+ b). x: [in_rows][ld], y: [out][ld], same n and ld.
  void forward(Runtime& rt, const PointView& x, const PointView& y, bool add_bias = true) const;
  // grads: dW += x dy^T (through outer_accumulate), db += rowsum(dy) (when with_bias); dx (+)= W dy
  // when dx is given.
  void backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView* dx, bool accumulate_dx = false,
                bool with_bias = true) const;

  size_t in_rows() const { return in_; }
  size_t out() const { return out_; }
  size_t weight_offset() const { return w_off_; }
  size_t bias_offset() const { return b_off_; }
  // Multiply-adds per point of the forward pass.
  size_t flops_per_point() const { return 2 * in_ * out_; }

 private:
  ParameterStore* store_;
  size_t in_, out_, w_off_, b_off_;
};

}  // namespace skirt::nn
