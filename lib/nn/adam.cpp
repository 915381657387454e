// adam.cpp: Adam step launches over the parameter store.
#include "nn/adam.hpp"

#include <cmath>

#include "base/error.hpp"
#include "nn/ops.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

Adam::Adam(Runtime& rt, ParameterStore& store, const AdamOptions& options) : store_(&store), opt_(options) {
  require(store.allocated(), ErrorCode::kInvalidArgument, "Adam: the parameter store is not allocated");
  for (const auto& e : store.entries()) {
    size_t end = e.offset + e.count;
    // Segments tile the store, alignment gaps included (their gradients stay zero, so the step leaves
    // them as they are), so that a step with zero_grads clears every gradient.
    if (!segments_.empty()) segments_.back().count = e.offset - segments_.back().off;
    if (!segments_.empty() && segments_.back().group == e.group) {
      segments_.back().count = end - segments_.back().off;
    } else {
      segments_.push_back({e.offset, e.count, e.group});
    }
  }
  const size_t n = std::max<size_t>(1, store.n_params());
  m_ = Buffer(rt, n * sizeof(float));
  v_ = Buffer(rt, n * sizeof(float));
  m_.fill(rt, 0.f);
  v_.fill(rt, 0.f);
}

void Adam::step(Runtime& rt, bool zero_grads) {
  ++t_;
  const double bc1 = 1.0 - std::pow(static_cast<double>(opt_.beta1), static_cast<double>(t_));
  const double bc2 = 1.0 - std::pow(static_cast<double>(opt_.beta2), static_cast<double>(t_));
  cl_kernel k = rt.kernel("nn_adam", "skirt_nn_adam_step");
  for (const auto& s : segments_) {
    auto it = opt_.lr.find(s.group);
    require(it != opt_.lr.end(), ErrorCode::kInvalidArgument,
            "Adam: no learning rate for parameter group " + std::to_string(s.group));
    if (it->second == 0.f) {  // a frozen group (fitting codes only): no update, its moments unused
      if (zero_grads) store_->zero_grad(rt, s.off, s.count);
      continue;
    }
    const float step_size = static_cast<float>(double(it->second) * scale_ / bc1);
    const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(bc2));
    set_args(k, store_->params(), store_->grads(), m_, v_, u32(s.off), u32(s.count), opt_.beta1, opt_.beta2, opt_.eps,
             step_size, inv_sqrt_bc2, cl_int{zero_grads});
    launch1d(rt, k, (s.count + 15) / 16, 64);  // 16 parameters per work-item
  }
}

std::vector<float> Adam::get_state(Runtime& rt) const {
  std::vector<float> m = m_.to_vector(rt), v = v_.to_vector(rt);
  m.insert(m.end(), v.begin(), v.end());
  return m;
}

void Adam::set_state(Runtime& rt, const std::vector<float>& mv, long steps) {
  require(mv.size() == m_.floats() + v_.floats(), ErrorCode::kInvalidSize, "Adam::set_state: size");
  m_.write(rt, mv.data(), m_.bytes());
  v_.write(rt, mv.data() + m_.floats(), v_.bytes());
  t_ = steps;
}

}  // namespace skirt::nn
