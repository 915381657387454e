// loss_launch.hpp: internal helper shared by the loss and weight routines: checks a term's output
// slot, sizes the partial-sum scratch, works out the gradient factor for the reduction, and runs
// pass 1 (a term kernel of geom_loss.cl) followed by pass 2 (geom_reduce.cl).
#pragma once

#include <cstddef>

#include "geometry/losses.hpp"
#include "runtime/cl.hpp"
#include "runtime/launch.hpp"

namespace skirt::geometry::detail {

constexpr size_t kLossWg = 128;    // the local size of geom_loss.cl's terms (any power of two)
constexpr size_t kReduceWg = 128;  // GEOM_RWG in geom_reduce.cl

class TermLaunch {
 public:
  // `iterated` is the batch whose points the term sums over; comp_div the extra divisor (channels).
  TermLaunch(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& iterated, float comp_div, Grad grad,
             const char* what);
  float gscale() const { return gscale_; }
  int gs_per_frame() const { return gs_per_frame_; }
  Buffer& partial() { return *partial_; }
  // Launches pass 1 (k, arguments already set) over the iterated batch, then the reduction.
  void run(cl_kernel k);
  // Sets a term kernel's arguments, its own (`lead`) then those every term ends with (the per-point
  // weight or a dummy, has_weight, the gradient or a dummy, has_grad, gscale, gs_per_frame, the
  // partial sums, local scratch), and runs it.
  template <class... Args>
  void run(cl_kernel k, const Buffer* weight, const Args&... lead) {
    set_args(k, lead..., weight ? *weight : ws_.dummy(), static_cast<cl_int>(weight != nullptr),
             grad_ ? *grad_ : ws_.dummy(), static_cast<cl_int>(grad_ != nullptr), static_cast<cl_float>(gscale_),
             static_cast<cl_int>(gs_per_frame_), *partial_, LocalMem{kLossWg * sizeof(float)});
    run(k);
  }

 private:
  Runtime& rt_;
  LossWorkspace& ws_;
  TermOut out_;
  const PointBatch& batch_;
  float comp_div_;
  const Buffer* grad_;
  unsigned groups_ = 0;
  Buffer* partial_ = nullptr;
  float gscale_ = 0.f;
  int gs_per_frame_ = 0;
};

// Throws kInvalidSize unless w (when given) holds frames * pad elements of elem_bytes.
void check_per_point(const PointBatch& b, const Buffer* w, size_t elem_bytes, const char* what);

}  // namespace skirt::geometry::detail
