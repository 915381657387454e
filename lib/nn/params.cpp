// params.cpp: ParameterStore registration, host initialisation and device transfers.
#include "nn/params.hpp"

#include <cmath>

#include "base/error.hpp"
#include "runtime/launch.hpp"

namespace skirt::nn {

size_t ParameterStore::add(const std::string& name, size_t count, int group) {
  require(!allocated(), ErrorCode::kInvalidArgument, "ParameterStore::add('" + name + "') after allocate()");
  size_t off = round_up(host_size_, 16);
  entries_.push_back({name, off, count, group});
  host_size_ = off + count;
  host_.resize(host_size_, 0.f);
  return off;
}

size_t ParameterStore::add_state(const std::string& name, size_t count, float value) {
  require(!allocated(), ErrorCode::kInvalidArgument, "ParameterStore::add_state('" + name + "') after allocate()");
  size_t off = state_host_.size();
  state_entries_.push_back({name, off, count, 0});
  state_host_.resize(off + count, value);
  return off;
}

void ParameterStore::init_uniform(size_t offset, size_t count, float bound) {
  for (size_t i = 0; i < count; ++i) host_[offset + i] = bound * (2.f * rng_.uniform() - 1.f);
}

void ParameterStore::init_normal(size_t offset, size_t count, float sigma) {
  for (size_t i = 0; i < count; ++i) host_[offset + i] = sigma * rng_.normal();
}

void ParameterStore::allocate(Runtime& rt) {
  require(!allocated(), ErrorCode::kInvalidArgument, "ParameterStore::allocate() called twice");
  if (host_.empty()) host_.push_back(0.f);
  if (state_host_.empty()) state_host_.push_back(0.f);
  params_ = Buffer::from(rt, host_);
  grads_ = Buffer(rt, host_.size() * sizeof(float));
  grads_.fill(rt, 0.f);
  state_ = Buffer::from(rt, state_host_);
}

const ParamEntry& ParameterStore::entry(const std::string& name) const {
  for (const auto& e : entries_)
    if (e.name == name) return e;
  fail(ErrorCode::kInvalidArgument, "ParameterStore: no parameter named '" + name + "'");
}

void ParameterStore::set(Runtime& rt, const std::vector<float>& v) {
  require(v.size() == params_.floats(), ErrorCode::kInvalidSize,
          "ParameterStore::set: " + std::to_string(v.size()) + " values for " + std::to_string(params_.floats()));
  params_.write(rt, v.data(), v.size() * sizeof(float));
}

void ParameterStore::set_grads(Runtime& rt, const std::vector<float>& v) {
  require(v.size() == grads_.floats(), ErrorCode::kInvalidSize,
          "ParameterStore::set_grads: " + std::to_string(v.size()) + " values for " + std::to_string(grads_.floats()));
  grads_.write(rt, v.data(), v.size() * sizeof(float));
}

void ParameterStore::set_state(Runtime& rt, const std::vector<float>& v) {
  require(v.size() == state_.floats(), ErrorCode::kInvalidSize,
          "ParameterStore::set_state: " + std::to_string(v.size()) + " values for " + std::to_string(state_.floats()));
  state_.write(rt, v.data(), v.size() * sizeof(float));
}

void ParameterStore::zero_grad(Runtime& rt) { grads_.fill(rt, 0.f); }

void ParameterStore::zero_grad(Runtime& rt, size_t off, size_t count) {
  require(off + count <= n_params(), ErrorCode::kInvalidArgument, "ParameterStore::zero_grad: range outside the store");
  if (count) grads_.fill(rt, 0.f, count * sizeof(float), off * sizeof(float));
}

}  // namespace skirt::nn
