// test_kernels_compile.cpp: every embedded kernels/*.cl program compiles on the test device with its
// default defines (each file is self-contained: tunables have #ifndef defaults).
#include <gtest/gtest.h>

#include "runtime/embedded_kernels.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

using namespace skirt;

TEST(KernelsCompile, EveryEmbeddedProgramBuilds) {
  Runtime& rt = test::runtime();
  const auto built = rt.build_all_programs();
  EXPECT_EQ(built.size() + 1, kernel_program_names().size());  // all but common.cl, which is prepended
  for (const auto& n : built) RecordProperty(n, "built");
}
