// test_support.hpp: shared helpers for the GoogleTest suites (a process-wide OpenCL runtime on the
// default device, temp folders, random arrays).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace skirt {
class Runtime;
}

namespace skirt::test {

// One runtime per test process, created on first use (default device selection, env overrides apply).
Runtime& runtime();

// A fresh empty folder under the system temp dir, removed at process exit.
std::string temp_dir();

// Uniform random floats in [lo, hi), deterministic from the seed.
std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f);

// Folder of checked-in test data (tests/data), from SKIRT_TEST_DATA or the source tree.
std::string data_dir();

}  // namespace skirt::test
