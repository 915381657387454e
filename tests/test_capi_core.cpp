// test_capi_core.cpp: the C API's versions, statuses, per-thread errors, devices and contexts (options,
// borrowed OpenCL objects, info JSON, warm-up, GEMM self-test, tuning), linked like a host application.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "skirt.h"

namespace {

struct Ctx {
  skirt_context* c = nullptr;
  Ctx() { EXPECT_EQ(skirt_context_create(nullptr, &c), SKIRT_OK) << skirt_last_error(); }
  ~Ctx() { skirt_context_destroy(c); }
};

}  // namespace

TEST(CapiCore, VersionsAndStatusStrings) {
  EXPECT_EQ(skirt_version_major(), SKIRT_VERSION_MAJOR);
  EXPECT_EQ(skirt_version_minor(), SKIRT_VERSION_MINOR);
  EXPECT_EQ(skirt_version_patch(), SKIRT_VERSION_PATCH);
  EXPECT_STREQ(skirt_version_string(), SKIRT_VERSION_STRING);
  EXPECT_STREQ(skirt_status_string(SKIRT_OK), "success");
  std::string seen;
  for (int s = SKIRT_ERROR_INVALID_ARGUMENT; s <= SKIRT_ERROR_INTERNAL; ++s) {
    const std::string m = skirt_status_string(static_cast<skirt_status>(s));
    EXPECT_FALSE(m.empty());
    EXPECT_EQ(seen.find("|" + m + "|"), std::string::npos) << "duplicate string " << m;
    seen += "|" + m + "|";
  }
  EXPECT_STREQ(skirt_status_string(static_cast<skirt_status>(999)), "unknown status");
}

TEST(CapiCore, LastErrorIsPerThreadAndClearedOnSuccess) {
  size_t n = 0;
  ASSERT_EQ(skirt_device_count(nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_last_error(), "count"), nullptr);
  std::string other = "unset";
  std::thread t([&] { other = skirt_last_error(); });
  t.join();
  EXPECT_EQ(other, "");  // another thread does not see this thread's failure
  ASSERT_EQ(skirt_device_count(&n), SKIRT_OK);
  EXPECT_STREQ(skirt_last_error(), "");
}

TEST(CapiCore, Devices) {
  size_t n = 0;
  ASSERT_EQ(skirt_device_count(&n), SKIRT_OK);
  ASSERT_GE(n, 1u);
  skirt_device_info_init(nullptr);  // harmless
  skirt_device_info info;
  skirt_device_info_init(&info);
  EXPECT_EQ(info.struct_size, sizeof info);
  ASSERT_EQ(skirt_device_get(0, &info), SKIRT_OK);
  EXPECT_GT(std::strlen(info.device_name), 0u);
  EXPECT_GT(info.compute_units, 0u);
  EXPECT_GT(info.global_mem_bytes, 0u);
  EXPECT_GE(info.platform_index, 0);
  EXPECT_EQ(skirt_device_get(n, &info), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_last_error(), "out of range"), nullptr);
  EXPECT_EQ(skirt_device_get(0, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  info.struct_size = 8;  // an older, smaller struct than this version writes
  EXPECT_EQ(skirt_device_get(0, &info), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_last_error(), "struct_size"), nullptr);
}

TEST(CapiCore, ContextOptions) {
  skirt_context* c = nullptr;
  EXPECT_EQ(skirt_context_create(nullptr, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_context_options_init(nullptr);
  skirt_context_options o;
  skirt_context_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_EQ(o.platform_index, -1);
  EXPECT_EQ(o.use_environment, 1);
  o.struct_size = 0;
  EXPECT_EQ(skirt_context_create(&o, &c), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(c, nullptr);
  skirt_context_options_init(&o);
  o.device_type = static_cast<skirt_device_type>(42);
  EXPECT_EQ(skirt_context_create(&o, &c), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_last_error(), "device_type"), nullptr);
  skirt_context_options_init(&o);
  o.use_environment = 0;
  o.device_name = "no-such-device-anywhere";
  EXPECT_EQ(skirt_context_create(&o, &c), SKIRT_ERROR_NO_DEVICE);
  skirt_context_options_init(&o);
  o.use_environment = 0;
  o.device_type = SKIRT_DEVICE_ACCELERATOR;  // PoCL's CPU device is not an accelerator
  const skirt_status s = skirt_context_create(&o, &c);
  if (s == SKIRT_OK) {
    skirt_device_info i;
    skirt_device_info_init(&i);
    EXPECT_EQ(skirt_context_device_info(c, &i), SKIRT_OK);
    EXPECT_EQ(i.type, SKIRT_DEVICE_ACCELERATOR);
    skirt_context_destroy(c);
  } else {
    EXPECT_EQ(s, SKIRT_ERROR_NO_DEVICE);
  }
  skirt_context_options_init(&o);
  o.cache_dir = "off";
  o.profiling = 1;
  ASSERT_EQ(skirt_context_create(&o, &c), SKIRT_OK) << skirt_last_error();
  skirt_context_destroy(c);
  skirt_context_destroy(nullptr);
}

TEST(CapiCore, ContextQueries) {
  Ctx ctx;
  ASSERT_NE(ctx.c, nullptr);
  skirt_device_info info;
  skirt_device_info_init(&info);
  EXPECT_EQ(skirt_context_device_info(ctx.c, &info), SKIRT_OK);
  EXPECT_EQ(skirt_context_device_info(nullptr, &info), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_device_info(ctx.c, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::strstr(skirt_context_last_error(ctx.c), "info"), nullptr);  // kept on the context
  EXPECT_STREQ(skirt_context_last_error(nullptr), "context handle is NULL");

  void *clc = nullptr, *clq = nullptr;
  EXPECT_EQ(skirt_context_cl_handles(ctx.c, &clc, &clq), SKIRT_OK);
  EXPECT_NE(clc, nullptr);
  EXPECT_NE(clq, nullptr);
  EXPECT_EQ(skirt_context_cl_handles(nullptr, &clc, &clq), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_cl_handles(ctx.c, nullptr, &clq), SKIRT_ERROR_INVALID_ARGUMENT);

  size_t need = 0;
  ASSERT_EQ(skirt_context_info_json(ctx.c, nullptr, 0, &need), SKIRT_OK);
  ASSERT_GT(need, 10u);
  std::string buf(need, 'x');
  ASSERT_EQ(skirt_context_info_json(ctx.c, buf.data(), buf.size(), nullptr), SKIRT_OK);
  EXPECT_EQ(buf[0], '{');
  EXPECT_EQ(std::strlen(buf.c_str()), need - 1);
  EXPECT_NE(buf.find(info.device_name), std::string::npos);
  char small[5];
  EXPECT_EQ(skirt_context_info_json(ctx.c, small, sizeof small, &need), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(std::strlen(small), 4u);  // truncated, NUL-terminated
  EXPECT_EQ(skirt_context_info_json(ctx.c, nullptr, 8, &need), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_info_json(nullptr, nullptr, 0, &need), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST(CapiCore, BorrowedOpenClObjects) {
  Ctx owner;
  void *clc = nullptr, *clq = nullptr;
  ASSERT_EQ(skirt_context_cl_handles(owner.c, &clc, &clq), SKIRT_OK);
  skirt_context* b = nullptr;
  EXPECT_EQ(skirt_context_create_from_cl(clc, nullptr, nullptr, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_create_from_cl(clc, clq, nullptr, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_context_options o;
  skirt_context_options_init(&o);
  o.struct_size = 3;
  EXPECT_EQ(skirt_context_create_from_cl(clc, clq, &o, &b), SKIRT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(skirt_context_create_from_cl(clc, clq, nullptr, &b), SKIRT_OK) << skirt_last_error();
  void *c2 = nullptr, *q2 = nullptr;
  EXPECT_EQ(skirt_context_cl_handles(b, &c2, &q2), SKIRT_OK);
  EXPECT_EQ(c2, clc);
  EXPECT_EQ(q2, clq);
  skirt_context_destroy(b);
  skirt_gemm_report r;
  skirt_gemm_report_init(&r);
  EXPECT_EQ(skirt_context_gemm_selftest(owner.c, 256, 32, 32, 1, &r), SKIRT_OK);  // owner unaffected
}

TEST(CapiCore, GemmSelftestAndWarmup) {
  Ctx ctx;
  skirt_gemm_report_init(nullptr);
  skirt_gemm_report r;
  skirt_gemm_report_init(&r);
  EXPECT_EQ(r.struct_size, sizeof r);
  ASSERT_EQ(skirt_context_gemm_selftest(ctx.c, 1024, 64, 48, 2, &r), SKIRT_OK) << skirt_context_last_error(ctx.c);
  EXPECT_EQ(r.m, 1024u);
  EXPECT_EQ(r.k, 48u);
  EXPECT_GT(r.gflops, 0.0);
  EXPECT_GT(r.seconds, 0.0);
  EXPECT_LT(r.max_rel_error, 1e-5);
  EXPECT_GT(std::strlen(r.path), 0u);
  EXPECT_EQ(skirt_context_gemm_selftest(nullptr, 16, 16, 16, 1, &r), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_gemm_selftest(ctx.c, 16, 16, 16, 1, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_gemm_selftest(ctx.c, 0, 5, 0, 1, &r), SKIRT_ERROR_INVALID_SIZE);
  r.struct_size = 4;
  EXPECT_EQ(skirt_context_gemm_selftest(ctx.c, 16, 16, 16, 1, &r), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_warmup(nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_context_warmup(ctx.c), SKIRT_OK) << skirt_context_last_error(ctx.c);
}

TEST(CapiCore, TuneValidatesAndCancels) {
  Ctx ctx;
  skirt_tune_options_init(nullptr);
  skirt_tune_options o;
  skirt_tune_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_GT(o.fraction, 0.0);
  EXPECT_EQ(skirt_context_tune(nullptr, &o), SKIRT_ERROR_INVALID_ARGUMENT);
  o.fraction = 1.5;
  EXPECT_EQ(skirt_context_tune(ctx.c, &o), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_tune_options_init(&o);
  o.struct_size = 2;
  EXPECT_EQ(skirt_context_tune(ctx.c, &o), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_tune_options_init(&o);
  int calls = 0;
  o.user = &calls;
  o.progress = [](const char* stage, double f, const char* msg, void* user) {
    ++*static_cast<int*>(user);
    EXPECT_STREQ(stage, "baseline");
    EXPECT_NE(msg, nullptr);
    return 1;  // stop at the first step
  };
  EXPECT_EQ(skirt_context_tune(ctx.c, &o), SKIRT_ERROR_CANCELLED);
  EXPECT_EQ(calls, 1);
  EXPECT_NE(std::strstr(skirt_context_last_error(ctx.c), "cancelled"), nullptr);
}

// Different contexts may be used from different threads at once; each thread keeps its own last error.
TEST(CapiCore, ContextsOnConcurrentThreads) {
  skirt_body* body = nullptr;
  ASSERT_EQ(skirt_body_create_procedural(nullptr, &body), SKIRT_OK);
  int32_t V = 0, J = 0;
  ASSERT_EQ(skirt_body_info(body, &V, &J, nullptr), SKIRT_OK);
  std::vector<float> results[2];
  std::string errors[2];
  auto work = [&](int t) {
    skirt_context* c = nullptr;
    if (skirt_context_create(nullptr, &c) != SKIRT_OK) return;
    std::vector<float> pose(size_t(J) * 3, 0.f), v(size_t(V) * 3);
    pose[3 * 18 + 2] = 0.3f * (t + 1);  // a different elbow angle per thread
    for (int i = 0; i < 5; ++i)
      if (skirt_body_pose(c, body, pose.data(), nullptr, 1, v.data(), v.size()) != SKIRT_OK) return;
    results[t] = v;
    pose[0] = std::nanf("");
    EXPECT_EQ(skirt_body_pose(c, body, pose.data(), nullptr, 1, v.data(), v.size()), SKIRT_ERROR_INVALID_VALUE);
    EXPECT_EQ(skirt_body_pose(c, body, pose.data(), nullptr, t + 1, v.data(), 0), SKIRT_ERROR_INVALID_SIZE);
    errors[t] = skirt_last_error();
    skirt_context_destroy(c);
  };
  std::thread a(work, 0), b(work, 1);
  a.join();
  b.join();
  ASSERT_EQ(results[0].size(), size_t(V) * 3);
  ASSERT_EQ(results[1].size(), size_t(V) * 3);
  EXPECT_NE(results[0], results[1]);
  // Each thread's pose matches the same pose computed here, on one thread.
  skirt_context* c = nullptr;
  ASSERT_EQ(skirt_context_create(nullptr, &c), SKIRT_OK);
  std::vector<float> pose(size_t(J) * 3, 0.f), v(size_t(V) * 3);
  pose[3 * 18 + 2] = 0.6f;
  ASSERT_EQ(skirt_body_pose(c, body, pose.data(), nullptr, 1, v.data(), v.size()), SKIRT_OK);
  for (size_t i = 0; i < v.size(); ++i) ASSERT_NEAR(v[i], results[1][i], 1e-6);
  skirt_context_destroy(c);
  skirt_body_destroy(body);
  EXPECT_NE(errors[0].find("buffer"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("buffer"), std::string::npos) << errors[1];
  EXPECT_NE(errors[0], errors[1]);  // each names its own sizes (1 vs 2 frames)
}
