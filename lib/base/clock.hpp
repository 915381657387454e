// clock.hpp: the one monotonic clock the library times itself with (progress, ETA, phase logs).
#pragma once

#include <chrono>

namespace skirt {

// Seconds on the steady clock (an arbitrary origin: only differences mean anything).
inline double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace skirt
