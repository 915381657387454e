// params.hpp: ParameterStore, one contiguous device buffer for all trainable parameters of a network
// (and one for their gradients, one for non-trainable state such as BN running statistics), with
// per-tensor views (offsets) and optimiser groups. Layers register tensors while the network is
// built, fill their initial values on the host, and the store uploads everything in allocate().
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/rng.hpp"
#include "runtime/buffer.hpp"

namespace skirt::nn {

// Optimiser groups (Adam learning rates are per group).
enum ParamGroup : int { kGroupNetwork = 0, kGroupCodes = 1 };

struct ParamEntry {
  std::string name;
  size_t offset = 0, count = 0;  // in floats
  int group = kGroupNetwork;
};

class ParameterStore {
 public:
  explicit ParameterStore(uint32_t seed = 0) : rng_(seed) {}

  // Registers `count` trainable floats; returns the offset. Offsets are aligned to 16 floats.
  size_t add(const std::string& name, size_t count, int group = kGroupNetwork);
  // Registers `count` non-trainable floats initialised to `value`; returns the offset in state().
  size_t add_state(const std::string& name, size_t count, float value);

  // Host-side initial values (valid until allocate()); padding between tensors stays zero.
  float* host(size_t offset) { return host_.data() + offset; }
  // PyTorch's default Conv/Linear init: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) (kaiming_uniform, a=sqrt(5)).
  void init_uniform(size_t offset, size_t count, float bound);
  void init_normal(size_t offset, size_t count, float sigma);

  // Creates the device buffers (params from the host values, grads zero, state from its values).
  void allocate(Runtime& rt);
  bool allocated() const { return static_cast<bool>(params_); }

  size_t n_params() const { return host_size_; }  // floats in the params buffer (with alignment gaps)
  size_t n_state() const { return state_host_.size(); }
  const std::vector<ParamEntry>& entries() const { return entries_; }
  const ParamEntry& entry(const std::string& name) const;

  cl_mem params() const { return params_.mem(); }
  cl_mem grads() const { return grads_.mem(); }
  cl_mem state() const { return state_.mem(); }

  std::vector<float> get(Runtime& rt) const { return params_.to_vector(rt); }
  void set(Runtime& rt, const std::vector<float>& values);
  std::vector<float> get_grads(Runtime& rt) const { return grads_.to_vector(rt); }
  void set_grads(Runtime& rt, const std::vector<float>& values);
  std::vector<float> get_state(Runtime& rt) const { return state_.to_vector(rt); }
  void set_state(Runtime& rt, const std::vector<float>& values);
  void zero_grad(Runtime& rt);
  // Zeroes the gradients of params [off, off + count).
  void zero_grad(Runtime& rt, size_t off, size_t count);

 private:
  Rng rng_;  // portable (PCG32): the same initial weights from every standard library
  std::vector<ParamEntry> entries_, state_entries_;
  std::vector<float> host_, state_host_;
  size_t host_size_ = 0;
  Buffer params_, grads_, state_;
};

}  // namespace skirt::nn
