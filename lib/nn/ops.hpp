// ops.hpp: stateless device ops on channel-first point features (see tensor.hpp for the layout):
// bias add / bias gradient, activations forward and backward, row-block copies (concatenation and
// its backward split), NeRF positional encoding, softmax over channels. All only touch the n valid
// columns. Backward ops take `accumulate` to add into dx instead of overwriting it.
#pragma once

#include <cstdint>

#include "nn/tensor.hpp"

namespace skirt::nn {

enum class ActKind : int { kNone = 0, kSoftplus = 1, kLeaky = 2 };

// An activation and its parameters: softplus (beta, threshold) as torch.nn.Softplus, leaky ReLU
// (slope), ReLU = leaky with slope 0.
struct Activation {
  ActKind kind = ActKind::kNone;
  float p0 = 0.f, p1 = 0.f;
  static Activation none() { return {}; }
  static Activation softplus(float beta = 1.f, float threshold = 20.f) { return {ActKind::kSoftplus, beta, threshold}; }
  static Activation leaky_relu(float slope = 0.01f) { return {ActKind::kLeaky, slope, 0.f}; }
  static Activation relu() { return {ActKind::kLeaky, 0.f, 0.f}; }
};

// Checked narrowing for kernel arguments.
cl_uint u32(size_t v);

// Chunks of a two-pass reduction over n elements: about 2048 each, at most 256, each a multiple of 16
// elements (float16 loads) except the last. The one chunking policy of every two-pass reduction
// (row sums, narrow weight gradients, BatchNorm statistics).
struct ReductionChunks {
  size_t count, chunk;
};
ReductionChunks reduction_chunks(size_t n);
// Launches a kernel that handles 16 consecutive columns per work-item: (ceil(n/16), rows).
void launch_vec16(Runtime& rt, cl_kernel k, size_t n, size_t rows);

// y[r][j] += bias[r] (bias at element offset b_off of `params`).
void bias_add(Runtime& rt, const PointView& y, cl_mem params, size_t b_off);
// grad[r] += sum_j dy[r][j].
void bias_grad(Runtime& rt, const PointView& dy, cl_mem grads, size_t g_off);

// y = act(x) (y may be x).
void act_forward(Runtime& rt, const Activation& a, const PointView& x, const PointView& y);
// dx (+)= dy * act'(x), x being the activation's input (dx may be dy).
void act_backward(Runtime& rt, const Activation& a, const PointView& x, const PointView& dy, const PointView& dx,
                  bool accumulate = false);

// dst (+)= src, same shape: concatenation is writing blocks into row ranges of one tensor.
void copy_rows(Runtime& rt, const PointView& src, const PointView& dst, bool accumulate = false);

// x[r][j] *= s[0][j]: every row of x scaled by a one-row per-point factor s (s.n == x.n).
void scale_cols(Runtime& rt, const PointView& x, const PointView& s);

// NeRF positional encoding: rows [x, sin(f0 x), cos(f0 x), ...], f_k = 2^k (times pi when with_pi);
// y has x.c * (1 + 2 * nfreq) rows.
size_t pe_channels(size_t d, size_t nfreq);
void pe_forward(Runtime& rt, const PointView& x, const PointView& y, size_t nfreq, bool with_pi);
void pe_backward(Runtime& rt, const PointView& x, const PointView& dy, const PointView& dx, size_t nfreq, bool with_pi,
                 bool accumulate = false);

// Softmax over channels per point; backward from the forward's output y (dx may be dy).
void softmax_forward(Runtime& rt, const PointView& x, const PointView& y);
void softmax_backward(Runtime& rt, const PointView& y, const PointView& dy, const PointView& dx);

// Batch b of a map view seen as a point view [c][h*w] (for elementwise ops on maps).
PointView as_points(const MapView& m, size_t b);

}  // namespace skirt::nn
