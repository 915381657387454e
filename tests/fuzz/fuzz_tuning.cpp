// fuzz_tuning.cpp: libFuzzer target for the GEMM tuning file that `skirt tune` writes into the cache
// folder and every context reads (runtime::parse_tuning).
#include <vector>

#include "fuzz_common.hpp"
#include "runtime/tuning.hpp"

SKIRT_FUZZ_TARGET(tuning) {
  skirt_fuzz::guarded(
      [&] { (void)skirt::parse_tuning(std::vector<unsigned char>(data, data + size), "fuzz-device", "fuzz.json"); });
}
