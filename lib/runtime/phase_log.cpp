// phase_log.cpp: PhaseScope (see phase_log.hpp).
#include "runtime/phase_log.hpp"

#include <algorithm>
#include <cstdio>
#include <vector>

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

std::string KernelLog::table() const {
  std::vector<std::pair<std::string, Entry>> rows(kernels.begin(), kernels.end());
  std::sort(rows.begin(), rows.end(), [](const auto& a, const auto& b) { return a.second.ms > b.second.ms; });
  double total = 0;
  for (const auto& r : rows) total += r.second.ms;
  std::string out;
  char line[256];
  for (const auto& [name, e] : rows) {
    std::snprintf(line, sizeof line, "%-40s %7ld calls %10.1f ms %5.1f %%\n", name.c_str(), e.calls, e.ms,
                  total > 0 ? 100.0 * e.ms / total : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%-40s %13s %10.1f ms\n", "total", "", total);
  return out + line;
}

}  // namespace skirt
