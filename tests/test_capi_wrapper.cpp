// test_capi_wrapper.cpp: the header-only C++ wrapper (RAII, exceptions with status and message) over
// the shared library, linked like a host application would (public headers only).
#include <gtest/gtest.h>

#include <cstring>

#include "skirt.hpp"

TEST(Wrapper, VersionsMatchTheHeader) {
  EXPECT_EQ(skirt::version(), SKIRT_VERSION_STRING);
  EXPECT_EQ(skirt_version_major(), SKIRT_VERSION_MAJOR);
  EXPECT_EQ(skirt_version_patch(), SKIRT_VERSION_PATCH);
}

TEST(Wrapper, DevicesAndContextInfo) {
  const auto devs = skirt::devices();
  ASSERT_FALSE(devs.empty());
  skirt::Context ctx;
  const auto d = ctx.device();
  EXPECT_GT(std::strlen(d.device_name), 0u);
  const std::string j = ctx.info_json();
  EXPECT_NE(j.find("\"gemm_tuning\""), std::string::npos);
  EXPECT_NE(j.find("\"Xgemm\""), std::string::npos);
  EXPECT_NE(j.find(d.device_name), std::string::npos);
}

TEST(Wrapper, ErrorsBecomeExceptionsWithStatusAndMessage) {
  skirt::ContextOptions o;
  o.device_name = "no-such-device-anywhere";
  o.use_environment = 0;
  try {
    skirt::Context ctx(o);
    FAIL();
  } catch (const skirt::ApiError& e) {
    EXPECT_EQ(e.status(), SKIRT_ERROR_NO_DEVICE);
    EXPECT_NE(std::string(e.what()).find("no OpenCL device matches"), std::string::npos) << e.what();
  }
  skirt::Context ctx;
  try {
    ctx.gemm_selftest(0, 3, 0);
    FAIL();
  } catch (const skirt::ApiError& e) {
    EXPECT_EQ(e.status(), SKIRT_ERROR_INVALID_SIZE);
    EXPECT_STREQ(skirt_context_last_error(ctx.get()), e.what());
  }
}

TEST(Wrapper, MoveTransfersOwnership) {
  skirt::Context a;
  skirt_context* raw = a.get();
  skirt::Context b(std::move(a));
  EXPECT_EQ(a.get(), nullptr);
  EXPECT_EQ(b.get(), raw);
  skirt::Context c;
  c = std::move(b);
  EXPECT_EQ(c.get(), raw);
}

TEST(Wrapper, BorrowedOpenClObjectsAreRetained) {
  skirt::Context owner;
  void* clctx = nullptr;
  void* clq = nullptr;
  owner.check(skirt_context_cl_handles(owner.get(), &clctx, &clq));
  ASSERT_NE(clctx, nullptr);
  {
    skirt::Context borrowed(clctx, clq);
    EXPECT_STREQ(borrowed.device().device_name, owner.device().device_name);
    const auto r = borrowed.gemm_selftest(512, 32, 32, 1);
    EXPECT_LT(r.max_rel_error, 1e-5);
  }
  // The owner still works after the borrower released its references.
  EXPECT_GT(owner.gemm_selftest(512, 32, 32, 1).gflops, 0.0);
  skirt_context* out = nullptr;
  EXPECT_EQ(skirt_context_create_from_cl(nullptr, clq, nullptr, &out), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(out, nullptr);
}

TEST(Wrapper, WarmupBuildsEveryProgram) {
  skirt::Context ctx;
  EXPECT_NO_THROW(ctx.warmup());
}
