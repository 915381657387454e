// adam.hpp: Adam (torch.optim.Adam: betas 0.9/0.999, eps 1e-8, no weight decay) over a
// ParameterStore, with a learning rate per parameter group (the reference: 3e-4 for network
// weights, 5e-4 for latent codes). Moments live on the device; one launch per run of consecutive
// tensors of the same group. A group whose rate is 0 is frozen: skipped (neither it nor its moments change).
#pragma once

#include <map>
#include <vector>

#include "nn/params.hpp"

namespace skirt::nn {

struct AdamOptions {
  float beta1 = 0.9f, beta2 = 0.999f, eps = 1e-8f;
  std::map<int, float> lr = {{kGroupNetwork, 3e-4f}, {kGroupCodes, 5e-4f}};
};

class Adam {
 public:
  Adam(Runtime& rt, ParameterStore& store, const AdamOptions& options = {});
  // One update from the store's gradients; with zero_grads they are zeroed in the same pass (as
  // store.zero_grad() would after it), else the caller zeroes them between steps.
  void step(Runtime& rt, bool zero_grads = false);
  long steps() const { return t_; }
  // Multiplies every group's rate from the next step on (a schedule's factor; 1 initially).
  void set_lr_scale(float scale) { scale_ = scale; }
  // Moment buffers (checkpointing).
  std::vector<float> get_state(Runtime& rt) const;
  // The device moment buffers, laid out like the store's params (for device-side swaps of code moments).
  cl_mem first_moment() const { return m_.mem(); }
  cl_mem second_moment() const { return v_.mem(); }
  void set_state(Runtime& rt, const std::vector<float>& mv, long steps);

 private:
  struct Segment {
    size_t off, count;
    int group;
  };
  ParameterStore* store_;
  AdamOptions opt_;
  std::vector<Segment> segments_;
  Buffer m_, v_;
  long t_ = 0;
  float scale_ = 1.f;
};

}  // namespace skirt::nn
