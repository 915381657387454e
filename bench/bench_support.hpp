// bench_support.hpp: what the Google Benchmark binaries share: the process's Runtime on the default
// device and the wall clock of manually timed iterations (rt.finish() around the timed work).
#pragma once

#include <chrono>
#include <memory>

#include "runtime/runtime.hpp"

namespace skirt::bench {

inline Runtime& rt() {
  static std::unique_ptr<Runtime> r = Runtime::create(DeviceSelector{});
  return *r;
}

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
// Seconds one call of f takes (f waits for the device itself where it must).
template <class F>
double timed(F&& f) {
  const auto t0 = Clock::now();
  f();
  return seconds_since(t0);
}

}  // namespace skirt::bench
