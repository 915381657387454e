// tuner.hpp: runs CLBlast's tuners (Xgemm, XgemmDirect, Copy, Pad, Transpose, Padtranspose) for the
// runtime's device at skirt's shapes and stores the winner as the user tuning file.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "runtime/tuning.hpp"

namespace skirt {

class Runtime;

struct TuneOptions {
  double fraction = 0.02;  // share of the Xgemm search space tried
  size_t m = 4096, n = 256, k = 256;
  // Called between steps; return false to cancel (throws Error(kCancelled)).
  std::function<bool(const std::string& stage, double fraction, const std::string& message)> progress;
};

struct TuneResult {
  TuningEntry entry;  // what was saved (or the entry kept, when tuning did not beat it)
  double before_gflops = 0, after_gflops = 0;
  bool improved = false;
  std::string saved_path;
  std::vector<std::string> failed;  // the tuners (other than Xgemm, whose failure throws) that failed
};

TuneResult tune_device(Runtime& rt, const TuneOptions& options);

}  // namespace skirt
