// test_kernels_compile.cpp: every embedded kernels/*.cl program compiles on the test device with its
// default defines (each file is self-contained: tunables have #ifndef defaults).
#include <gtest/gtest.h>

#include <string>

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

// The define-selected variants of gemm_cpu.cl (the implicit-im2col conv driver, the transposed operands)
// compile too: the default build above leaves their #ifdef blocks out.
TEST(KernelsCompile, GemmCpuVariantsBuild) {
  Runtime& rt = test::runtime();
  for (const char* d : {"-DCONV_KS=3", "-DCONV_KS=5 -DMV=3 -DNR=8", "-DTRANS_A", "-DTRANS_B", "-DTRANS_A -DTRANS_B"}) {
    cl_kernel k = nullptr;
    EXPECT_NO_THROW(k = rt.kernel("gemm_cpu",
                                  std::string(d).find("CONV") != std::string::npos ? "skirt_gemm_cpu_conv"
                                                                                   : "skirt_gemm_cpu_kouter",
                                  d))
        << d;
    EXPECT_NE(k, nullptr) << d;
  }
}
