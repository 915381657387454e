// phase_log.hpp: per-phase wall-clock accounting of a training step, for benchmarks. Off by
// default: a PhaseScope then costs one pointer test and adds no queue syncs. With a PhaseLog set on
// the runtime, each scope finishes the queue at its start and end and adds the elapsed time to its
// phase (so phases must not nest, and a logged step is a little slower than an unlogged one).
#pragma once

#include <chrono>
#include <map>
#include <string>

namespace skirt {

class Runtime;

struct PhaseLog {
  std::map<std::string, double> ms;  // summed milliseconds per phase name
  void clear() { ms.clear(); }
};

struct KernelLog {
  struct Entry {
    double ms = 0;
    long calls = 0;
  };
  std::map<std::string, Entry> kernels;  // by kernel function name
  void clear() { kernels.clear(); }
  // "name calls ms share" lines, longest first.
  std::string table() const;
};

class PhaseScope {
 public:
  PhaseScope(Runtime& rt, const char* name);
  ~PhaseScope();
  PhaseScope(const PhaseScope&) = delete;
  PhaseScope& operator=(const PhaseScope&) = delete;

 private:
  Runtime& rt_;
  const char* name_;
  PhaseLog* log_;
  std::chrono::steady_clock::time_point t0_;
};

}  // namespace skirt
