// test_runtime.cpp: device discovery and selection, the kernel registry (memory and disk caches,
// build-failure logs), launches with explicit uniform work-groups, buffers and atomic files.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "runtime/buffer.hpp"
#include "runtime/device.hpp"
#include "runtime/embedded_kernels.hpp"
#include "runtime/launch.hpp"
#include "runtime/program_cache.hpp"
#include "runtime/runtime.hpp"
#include "runtime/tuning.hpp"
#include "test_support.hpp"

using namespace skirt;
namespace fs = std::filesystem;

namespace {
// Sets an environment variable for one scope.
struct ScopedEnv {
  std::string name;
  std::string old;
  bool had;
  ScopedEnv(const char* n, const char* v) : name(n) {
    const char* o = std::getenv(n);
    had = o != nullptr;
    if (had) old = o;
    if (v)
      setenv(n, v, 1);
    else
      unsetenv(n);
  }
  ~ScopedEnv() {
    if (had)
      setenv(name.c_str(), old.c_str(), 1);
    else
      unsetenv(name.c_str());
  }
};
}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Device, EnumeratesPoclAndSelectsByIndexNameAndType) {
  const auto all = enumerate_devices();
  ASSERT_FALSE(all.empty()) << "no OpenCL device: install pocl-opencl-icd";
  for (const auto& d : all) {
    EXPECT_FALSE(d.device_name.empty());
    EXPECT_FALSE(d.driver_version.empty());
    EXPECT_GT(d.compute_units, 0u);
  }
  ScopedEnv p("SKIRT_PLATFORM", nullptr), dv("SKIRT_DEVICE", nullptr);
  DeviceSelector by_index;
  by_index.platform_index = all[0].platform_index;
  by_index.device_index = all[0].device_index;
  EXPECT_EQ(select_device(by_index).device, all[0].device);
  DeviceSelector by_name;
  by_name.name_substring = all[0].device_name.substr(0, 5);
  EXPECT_NO_THROW(select_device(by_name));
  DeviceSelector by_type;
  by_type.type = all[0].type;
  EXPECT_NO_THROW(select_device(by_type));
}

TEST(Device, DefaultPrefersAGpuElseTheFirstDevice) {
  ScopedEnv p("SKIRT_PLATFORM", nullptr), dv("SKIRT_DEVICE", nullptr);
  const auto all = enumerate_devices();
  ASSERT_FALSE(all.empty());
  const auto chosen = select_device(DeviceSelector{});
  const DeviceInfo* gpu = nullptr;
  for (const auto& d : all)
    if (!gpu && (d.type & CL_DEVICE_TYPE_GPU)) gpu = &d;
  EXPECT_EQ(chosen.device, gpu ? gpu->device : all[0].device);
}

TEST(Device, NoMatchGivesAnActionableError) {
  ScopedEnv p("SKIRT_PLATFORM", nullptr), dv("SKIRT_DEVICE", nullptr);
  DeviceSelector s;
  s.name_substring = "no-such-device-xyz";
  try {
    select_device(s);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNoDevice);
    EXPECT_NE(std::string(e.what()).find("available devices"), std::string::npos) << e.what();
  }
}

TEST(Device, EnvironmentOverridesSelection) {
  const auto all = enumerate_devices();
  ASSERT_FALSE(all.empty());
  {
    ScopedEnv dv("SKIRT_DEVICE", "definitely-not-a-device");
    EXPECT_THROW(select_device(DeviceSelector{}), Error);
    DeviceSelector no_env;
    no_env.use_environment = false;
    EXPECT_NO_THROW(select_device(no_env));
  }
  {
    ScopedEnv pl("SKIRT_PLATFORM", std::to_string(all[0].platform_index).c_str());
    ScopedEnv dv("SKIRT_DEVICE", all[0].device_name.substr(0, 4).c_str());
    EXPECT_EQ(select_device(DeviceSelector{}).platform_index, all[0].platform_index);
  }
}

TEST(Device, PlatformSelectedByName) {
  const auto all = enumerate_devices();
  ASSERT_FALSE(all.empty());
  ScopedEnv dv("SKIRT_DEVICE", nullptr);
  for (const auto& d : all) {
    // A case-insensitive substring of the name selects that platform (e.g. SKIRT_PLATFORM=rusticl).
    std::string part = d.platform_name.substr(0, std::min<size_t>(d.platform_name.size(), 8));
    for (auto& c : part) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    ScopedEnv pl("SKIRT_PLATFORM", part.c_str());
    const DeviceInfo chosen = select_device(DeviceSelector{});
    EXPECT_NE(chosen.platform_name.find(d.platform_name.substr(0, part.size())), std::string::npos)
        << "SKIRT_PLATFORM=" << part << " chose " << chosen.platform_name;
  }
}

TEST(Device, UnknownPlatformNameIsAClearError) {
  const auto all = enumerate_devices();
  ASSERT_FALSE(all.empty());
  ScopedEnv pl("SKIRT_PLATFORM", "no-such-platform-xyz"), dv("SKIRT_DEVICE", nullptr);
  try {
    select_device(DeviceSelector{});
    FAIL() << "a platform name that matches nothing was accepted";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), ErrorCode::kNoDevice);
    EXPECT_NE(msg.find("no OpenCL platform matches SKIRT_PLATFORM=no-such-platform-xyz"), std::string::npos) << msg;
    for (const auto& d : all) EXPECT_NE(msg.find(d.platform_name), std::string::npos) << msg;  // lists what exists
  }
}

TEST(Kernels, EveryProgramIsEmbedded) {
  const auto names = kernel_program_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "common"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "gemm_skinny"), names.end());
  for (const auto& n : names) EXPECT_FALSE(kernel_source(n).empty()) << n;
  EXPECT_THROW(kernel_source("no_such_program"), Error);
}

TEST(Kernels, DeveloperOverrideReadsFromAFolder) {
  const std::string dir = test::temp_dir();
  std::ofstream(dir + "/util.cl") << "// override\n__kernel void only_here(){}\n";
  ScopedEnv k("SKIRT_KERNEL_DIR", dir.c_str());
  EXPECT_NE(kernel_source("util").find("only_here"), std::string::npos);
  EXPECT_THROW(kernel_source("gemm_skinny"), Error);  // not in the folder: no silent fallback
}

TEST(Registry, CompilesOnceAndCachesInMemory) {
  Runtime& rt = test::runtime();
  cl_kernel a = rt.kernel("util", "skirt_util_fill");
  cl_kernel b = rt.kernel("util", "skirt_util_fill");
  EXPECT_EQ(a, b);
  cl_kernel c = rt.kernel("util", "skirt_util_fill", "-DSOMETHING=1");
  EXPECT_NE(a, c);  // another define set is another program
  EXPECT_THROW(rt.kernel("util", "no_such_kernel"), Error);
}

TEST(Registry, DiskCacheStoresAndReloadsBinaries) {
  const std::string dir = test::temp_dir();
  RuntimeOptions o;
  o.cache_dir = dir;
  o.apply_tuning = false;
  {
    auto rt = Runtime::create(DeviceSelector{}, o);
    rt->kernel("util", "skirt_util_fill", "-DCACHE_TEST=1");
    EXPECT_EQ(rt->program_cache().stores, 1);
    EXPECT_EQ(rt->program_cache().hits, 0);
  }
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir + "/programs")) {
    EXPECT_EQ(e.path().extension(), ".bin") << e.path();  // no temp files left behind
    ++files;
  }
  EXPECT_EQ(files, 1u);
  auto rt = Runtime::create(DeviceSelector{}, o);
  cl_kernel k = rt->kernel("util", "skirt_util_fill", "-DCACHE_TEST=1");
  EXPECT_EQ(rt->program_cache().hits, 1);
  // The cached binary really runs.
  Buffer b(*rt, 64 * 4);
  set_args(k, b, cl_uint(0), cl_uint(64), 2.5f);
  launch1d(*rt, k, 64, 64);
  for (float v : b.to_vector(*rt)) ASSERT_EQ(v, 2.5f);
}

TEST(Registry, UnusableCacheFolderTurnsTheCacheOffCleanly) {
  const std::string file = test::temp_dir() + "/a-file";
  std::ofstream(file) << "x";
  RuntimeOptions o;
  o.cache_dir = file + "/sub";  // a folder below a regular file cannot be created
  o.apply_tuning = false;
  auto rt = Runtime::create(DeviceSelector{}, o);
  EXPECT_FALSE(rt->program_cache().enabled());
  EXPECT_EQ(rt->cache_dir(), "");
  EXPECT_NO_THROW(rt->kernel("util", "skirt_util_fill"));
  ScopedEnv off("SKIRT_CACHE_DIR", "off");
  EXPECT_EQ(resolve_cache_dir(""), "");
}

TEST(Registry, CacheKeyCoversSourceOptionsAndDevice) {
  DeviceInfo d;
  d.device_name = "dev";
  d.driver_version = "1";
  d.platform_version = "p";
  const auto k = ProgramCache::key("src", "-DA", d);
  EXPECT_NE(k, ProgramCache::key("src2", "-DA", d));
  EXPECT_NE(k, ProgramCache::key("src", "-DB", d));
  DeviceInfo d2 = d;
  d2.driver_version = "2";
  EXPECT_NE(k, ProgramCache::key("src", "-DA", d2));
  EXPECT_EQ(k, ProgramCache::key("src", "-DA", d));
}

TEST(Registry, FailedBuildReportsTheFullLog) {
  const std::string dir = test::temp_dir();
  std::ofstream(dir + "/common.cl") << "\n";
  std::ofstream(dir + "/broken.cl") << "__kernel void k(__global float* x) { x[0] = undeclared_thing; }\n";
  ScopedEnv kd("SKIRT_KERNEL_DIR", dir.c_str());
  RuntimeOptions o;
  o.cache_dir = "off";
  o.apply_tuning = false;
  auto rt = Runtime::create(DeviceSelector{}, o);
  try {
    rt->kernel("broken", "k");
    FAIL() << "expected a build error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kBuild);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("kernels/broken.cl"), std::string::npos) << msg;
    EXPECT_NE(msg.find("undeclared_thing"), std::string::npos) << msg;  // the compiler's own words
  }
}

TEST(Registry, RequiresLinesPullInSharedSourcesOnce) {
  const std::string dir = test::temp_dir();
  std::ofstream(dir + "/common.cl") << "\n";
  std::ofstream(dir + "/helpers.cl") << "inline float twice(float x) { return 2.f * x; }\n";
  // Two requires of the same file (one indirect) must not define twice() twice.
  std::ofstream(dir + "/mid.cl") << "//@requires helpers\ninline float four(float x) { return twice(twice(x)); }\n";
  std::ofstream(dir + "/user.cl") << "//@requires helpers\n//@requires mid\n// a comment naming //@requires nothing\n"
                                     "__kernel void k(__global float* x) { x[get_global_id(0)] = four(1.f); }\n";
  ScopedEnv kd("SKIRT_KERNEL_DIR", dir.c_str());
  RuntimeOptions o;
  o.cache_dir = "off";
  o.apply_tuning = false;
  auto rt = Runtime::create(DeviceSelector{}, o);
  Buffer b(*rt, 8 * 4);
  cl_kernel k = rt->kernel("user", "k");
  set_args(k, b);
  launch1d(*rt, k, 8, 8);
  for (float v : b.to_vector(*rt)) ASSERT_EQ(v, 4.f);
}

TEST(Launch, NonMultipleGlobalSizesAreRoundedAndGuarded) {
  Runtime& rt = test::runtime();
  Buffer b(rt, 1000 * 4);
  b.fill(rt, 0.f);
  cl_kernel k = rt.kernel("util", "skirt_util_fill");
  set_args(k, b, cl_uint(10), cl_uint(977), 1.f);  // 977 is prime: never a multiple of the group
  launch1d(rt, k, 977, 64);
  const auto v = b.to_vector(rt);
  for (size_t i = 0; i < v.size(); ++i) ASSERT_EQ(v[i], (i >= 10 && i < 987) ? 1.f : 0.f) << i;
}

TEST(Buffer, CopiesFillsAndBoundsChecks) {
  Runtime& rt = test::runtime();
  std::vector<float> v = {1, 2, 3, 4, 5};
  Buffer b = Buffer::from(rt, v);
  EXPECT_EQ(b.to_vector(rt), v);
  b.fill(rt, 7.f, 8, 4);
  EXPECT_EQ(b.to_vector(rt), (std::vector<float>{1, 7, 7, 4, 5}));
  // A fill of whole 16-float blocks and a ragged tail at an unaligned offset.
  Buffer c(rt, 1000 * 4);
  c.fill(rt, 0.f);
  c.fill(rt, 2.f, 981 * 4, 7 * 4);
  const auto cv = c.to_vector(rt);
  for (size_t i = 0; i < cv.size(); ++i) ASSERT_EQ(cv[i], (i >= 7 && i < 988) ? 2.f : 0.f) << i;
  float x[10];
  EXPECT_THROW(b.read(rt, x, 40), Error);
  Buffer moved = std::move(b);
  EXPECT_FALSE(b);
  EXPECT_TRUE(moved);
}

// gather_blocks against a host loop: repeated and out-of-order frames, blocks of 16k + a ragged tail,
// strides larger than the blocks and a destination offset; bad indices and ranges are errors.
TEST(Buffer, GatherBlocksMatchesTheHostLoop) {
  Runtime& rt = test::runtime();
  const size_t frames = 7, len = 53, src_stride = 61, dst_stride = 70, dst_off = 9;
  std::vector<float> src(frames * src_stride + 5);
  for (size_t i = 0; i < src.size(); ++i) src[i] = float(i) * 0.5f - 3.f;
  const std::vector<int> idx = {6, 0, 3, 3, 1};
  Buffer s = Buffer::from(rt, src), id(rt, idx.size() * sizeof(int));
  id.write(rt, idx.data(), idx.size() * sizeof(int));
  const size_t dn = dst_off + idx.size() * dst_stride;
  Buffer d = Buffer::from(rt, std::vector<float>(dn, -1.f));
  gather_blocks(rt, s, d, {2, src_stride, dst_off, dst_stride, len}, idx, id);
  std::vector<float> want(dn, -1.f);
  for (size_t f = 0; f < idx.size(); ++f)
    for (size_t i = 0; i < len; ++i) want[dst_off + f * dst_stride + i] = src[2 + idx[f] * src_stride + i];
  EXPECT_EQ(d.to_vector(rt), want);
  EXPECT_THROW(gather_blocks(rt, s, d, {2, src_stride, dst_off, dst_stride, len}, {7}, id), Error);
  EXPECT_THROW(gather_blocks(rt, s, d, {0, src_stride, dst_off + 20, dst_stride, len}, idx, id), Error);
  EXPECT_THROW(gather_blocks(rt, s, d, {0, src_stride, 0, 0, len}, {-1}, id), Error);
}

TEST(Buffer, HugeAllocationIsAnOutOfMemoryError) {
  Runtime& rt = test::runtime();
  try {
    Buffer b(rt, size_t(1) << 50);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kOutOfMemory);
  }
}

TEST(Runtime, WrapsAHostContextAndRetainsIt) {
  Runtime& base = test::runtime();
  cl_context ctx = base.context();
  cl_command_queue q = base.queue();
  cl_uint before = 0, during = 0, after = 0;
  const bool counts_exact = base.info().platform_name.find("Portable Computing Language") != std::string::npos;
  clGetContextInfo(ctx, CL_CONTEXT_REFERENCE_COUNT, sizeof(before), &before, nullptr);
  {
    RuntimeOptions o;
    o.apply_tuning = false;
    auto rt = Runtime::wrap(ctx, q, o);
    clGetContextInfo(ctx, CL_CONTEXT_REFERENCE_COUNT, sizeof(during), &during, nullptr);
    // The spec calls the count "immediately stale"; PoCL's is exact, Rusticl's counts its own internal
    // references too, so the exact checks are PoCL's (elsewhere the wrap must still work and release).
    if (counts_exact) EXPECT_EQ(during, before + 1);
    EXPECT_EQ(rt->info().device, base.device());
    Buffer b(*rt, 16);
    b.fill(*rt, 3.f);
    EXPECT_EQ(b.to_vector(*rt)[3], 3.f);
  }
  clGetContextInfo(ctx, CL_CONTEXT_REFERENCE_COUNT, sizeof(after), &after, nullptr);
  if (counts_exact) EXPECT_EQ(after, before);
  EXPECT_THROW(Runtime::wrap(nullptr, q), Error);
}

TEST(Tuning, BuiltInEntryForPoclAndUserFileWins) {
  Runtime& rt = test::runtime();
  const auto builtin = builtin_tuning(rt.info());
  if (rt.info().platform_name.find("Portable Computing Language") != std::string::npos) {
    EXPECT_EQ(builtin.source, "built-in");
    EXPECT_EQ(builtin.kernels.at("Xgemm").at("MWG"), 128u);
  }
  const std::string dir = test::temp_dir();
  TuningEntry mine{"mine", "tuned", {{"GemmRoutine", {{"XGEMM_MIN_INDIRECT_SIZE", 200}}}}};
  save_tuning(dir, rt.info(), mine);
  const auto resolved = resolve_tuning(dir, rt.info());
  EXPECT_EQ(resolved.source.rfind("tuned: ", 0), 0u) << resolved.source;
  EXPECT_EQ(resolved.kernels.at("GemmRoutine").at("XGEMM_MIN_INDIRECT_SIZE"), 200u);
  // A damaged file falls back to the built-in entry.
  std::ofstream(tuning_file_path(dir, rt.info())) << "{not json";
  EXPECT_EQ(resolve_tuning(dir, rt.info()).source, builtin.source);
  // The parser names what is wrong (kFormat) for each kind of damage, and reads a good file.
  auto bytes = [](const std::string& t) { return std::vector<unsigned char>(t.begin(), t.end()); };
  const std::string head = R"({"format": "skirt-tuning-v1", "device": "dev", "kernels": )";
  const TuningEntry ok = parse_tuning(bytes(head + R"({"Xgemm": {"MWG": 64}}})"), "dev", "f.json");
  EXPECT_EQ(ok.kernels.at("Xgemm").at("MWG"), 64u);
  for (const auto& [text, part] : std::vector<std::pair<std::string, std::string>>{
           {"{not json", "not JSON"},
           {"[1, 2]", "not a skirt tuning file"},
           {R"({"format": 7})", "not a skirt tuning file"},
           {R"({"format": "skirt-tuning-v1", "device": "other", "kernels": {}})", "another device"},
           {head + "[]}", "no kernels object"},
           {head + R"({"Xgemm": 3}})", "not an object"},
           {head + R"({"Xgemm": {"MWG": -1}}})", "not a small integer"},
           {head + R"({"Xgemm": {"MWG": 1e300}}})", "not a small integer"},
           {head + R"({"Xgemm": {"MWG": "64"}}})", "not a small integer"}}) {
    try {
      parse_tuning(bytes(text), "dev", "f.json");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kFormat) << text;
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  }
}

TEST(Tuning, AppliedParametersAreInForce) {
  Runtime& rt = test::runtime();
  if (rt.tuning().kernels.count("Xgemm") == 0) GTEST_SKIP() << "no built-in entry for " << rt.info().device_name;
  for (const auto& [kernel, params] : rt.tuning().kernels) {
    const auto now = current_clblast_params(rt.info(), kernel);
    for (const auto& [k, v] : params) EXPECT_EQ(now.at(k), v) << kernel << "." << k;
  }
}

TEST(FsUtil, AtomicWriteLeavesNoTempFiles) {
  const std::string dir = test::temp_dir();
  write_file_atomic(dir + "/f.txt", "hello");
  EXPECT_EQ(read_file(dir + "/f.txt").size(), 5u);
  EXPECT_THROW(write_file_atomic(dir + "/no/such/dir/f.txt", "x"), Error);
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
  EXPECT_EQ(n, 1u);
  EXPECT_THROW(read_file(dir + "/missing"), Error);
}
