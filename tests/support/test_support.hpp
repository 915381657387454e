// test_support.hpp: shared helpers for the GoogleTest suites (a process-wide OpenCL runtime on the
// default device, temp folders, random arrays).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <initializer_list>
#include <random>
#include <string>
#include <vector>

#include "base/error.hpp"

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

// Runs f and checks it throws skirt::Error with `code` and a message holding every part.
template <class F>
void expect_error(F f, ErrorCode code, std::initializer_list<std::string> parts) {
  try {
    f();
  } catch (const Error& e) {
    EXPECT_EQ(static_cast<int>(e.code()), static_cast<int>(code)) << e.what();
    for (const std::string& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
    return;
  }
  ADD_FAILURE() << "no skirt::Error thrown";
}

// True when the runtime sums float atomics in a fixed order, so two training runs agree bit for bit:
// PoCL on the CPU with one worker thread (POCL_MAX_PTHREAD_COUNT=1, as ctest's *_exact entries run),
// whose work-groups then run one after another in index order.
bool deterministic_runtime();

// A resumed training run against an uninterrupted one (`resumed`: their largest difference; `noise`:
// the same between two uninterrupted runs). On a deterministic runtime both must be exactly 0; elsewhere
// float-atomics noise grows chaotically over the steps (2e-6 in one pair of runs, 2e-3 in the next), so
// only a loose bound holds: max(tol, 10 * noise), which still fails a resume that lost its state.
void expect_resume_matches(double resumed, double noise, double tol, const std::string& what);

// Folder of checked-in test data (tests/data), from SKIRT_TEST_DATA or the source tree.
std::string data_dir();

}  // namespace skirt::test
