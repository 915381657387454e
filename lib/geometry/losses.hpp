// losses.hpp: the SkiRT training losses (method.md §4) on device, with gradients to the predicted
// points, normals and other inputs. Every term is a two-pass device reduction: per-work-group partial
// sums, then one work-group writes per-frame means and the term's scalar into a slot of the
// workspace's scalar buffer. Nothing is read back until LossWorkspace::read(), once per step.
//
// Conventions (all fields in a PointBatch layout, see point_batch.hpp):
// - Values are the unweighted terms (the caller multiplies by 1e4, w_rgl, ... and sums). With
//   Reduction::kMeanOverPoints a term is sum over all points of the batch / total points (the
//   reference's mean over a [B, N, ...] tensor); kMeanOfFrameMeans averages per-frame means.
// - Gradients are accumulated: grad.buf += grad.scale * dTerm/dx, in the layout of x. Zero them first.
// - Nearest-neighbour indices come from PointGrid::nearest and carry no gradient: gradients flow
//   through the distance to the fixed matched point (as the reference).
// - Optional per-point weights (the point-adaptive lambda, [frame][pad] of the iterated set) multiply
//   each point's value; the divisor stays the point count.
// - Gradient scatters (s2m) use float atomics, so the last bits of dL/dp may vary between runs.
#pragma once

#include <vector>

#include "geometry/point_batch.hpp"
#include "runtime/buffer.hpp"

namespace skirt {

class Runtime;

namespace geometry {

enum class Reduction { kMeanOverPoints, kMeanOfFrameMeans };

// Device scalars for the loss terms of a step, plus reduction scratch.
class LossWorkspace {
 public:
  explicit LossWorkspace(Runtime& rt, int slots = 32);
  int slots() const { return slots_; }
  const Buffer& scalars() const { return scalars_; }
  // Every slot's value (blocking read: the only host sync of a step).
  std::vector<float> read(Runtime& rt) const;
  // Scratch for pass-1 partial sums (at least `floats`), and a 16-byte dummy for absent inputs.
  Buffer& partial(Runtime& rt, size_t floats);
  const Buffer& dummy() const { return dummy_; }

 private:
  int slots_;
  Buffer scalars_, partial_, dummy_;
};

// Where a term's results go: its slot, the reduction, and optionally per-frame means
// (a buffer of >= frames floats).
struct TermOut {
  int slot = 0;
  Reduction reduction = Reduction::kMeanOverPoints;
  Buffer* per_frame = nullptr;
};

// An accumulated gradient: *buf += scale * dTerm/dx (null buf: no gradient).
struct Grad {
  Buffer* buf = nullptr;
  float scale = 1.f;
};

// s2m: mean over scan points j of w_j |q_j - p_nn(j)|^2; nn_scan_to_pred is [frames][scan.pad].
// Gradient to the predicted points. scan_weight: [frames][scan.pad] or null.
void loss_s2m(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& scan, const PointBatch& pred,
              const Buffer& nn_scan_to_pred, const Buffer* scan_weight, Grad grad_pred);

// m2s point-to-plane: mean over predictions i of w_i ((q - p_i) . n_q)^2, q = scan[nn(i)], n_q its
// normal (scan_normals: a 3-channel field of `scan`); nn_pred_to_scan is [frames][pred.pad].
void loss_m2s_plane(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& pred, const PointBatch& scan,
                    const Buffer& scan_normals, const Buffer& nn_pred_to_scan, const Buffer* pred_weight,
                    Grad grad_pred);

// Normal L1 matched prediction -> scan: mean over predictions and xyz of w_i |n_pred - n_q|.
// pred_normals is a 3-channel field of `pred`; gradient to the predicted normals.
void loss_normal_l1(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& pred,
                    const Buffer& pred_normals, const PointBatch& scan, const Buffer& scan_normals,
                    const Buffer& nn_pred_to_scan, const Buffer* pred_weight, Grad grad_normals);

// Mean of squares of a C-channel field x of `layout`: per_component = true divides by points * C
// (L_rgl on the posed residuals 0.02 R r), false by points only (L_reproj: mean squared norm).
void loss_mean_square(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& x,
                      int channels, bool per_component, const Buffer* weight, Grad grad_x);

// Mean over points of w_i |x_i|^p, the p-th power (p > 0) of each point's Euclidean norm over C channels
// (L_reproj: p = 2 is loss_mean_square's, the released code; p = 1 the paper's Eq. 10).
void loss_mean_norm_pow(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& x,
                        int channels, float p, const Buffer* weight, Grad grad_x);

// Mean over points and channels of w_i |a - b| (L_LBS: a = predicted skinning weights, b = the field's).
void loss_mean_abs(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& a,
                   const Buffer& b, int channels, const Buffer* weight, Grad grad_a);

// Latent-code L2: mean over n floats of z^2.
void loss_latent_l2(Runtime& rt, LossWorkspace& ws, int slot, const Buffer& z, size_t n, Grad grad_z);

}  // namespace geometry
}  // namespace skirt
