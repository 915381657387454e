// phase_log.cpp: PhaseScope (see phase_log.hpp).
#include "runtime/phase_log.hpp"

#include "runtime/runtime.hpp"

namespace skirt {

PhaseScope::PhaseScope(Runtime& rt, const char* name) : rt_(rt), name_(name), log_(rt.phase_log()) {
  if (!log_) return;
  rt_.finish();
  t0_ = std::chrono::steady_clock::now();
}

PhaseScope::~PhaseScope() {
  if (!log_) return;
  clFinish(rt_.queue());  // not finish(): a destructor must not throw; an error resurfaces at the next call
  log_->ms[name_] += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
}

}  // namespace skirt
