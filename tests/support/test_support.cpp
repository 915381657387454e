// test_support.cpp: implementation of the shared test helpers.
#include "test_support.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>

#include "runtime/runtime.hpp"

namespace skirt::test {

Runtime& runtime() {
  // Never destroyed: releasing OpenCL objects from a static destructor runs after some drivers have torn
  // down their own state (Mesa 22.3's Rusticl then hangs or double-frees at exit). Still reachable, so
  // LeakSanitizer does not count it.
  static Runtime* rt = nullptr;
  static std::once_flag once;
  std::call_once(once, [] { rt = Runtime::create(DeviceSelector{}).release(); });
  return *rt;
}

bool deterministic_runtime() {
  const char* n = std::getenv("POCL_MAX_PTHREAD_COUNT");
  const DeviceInfo& d = runtime().info();
  return d.pocl && (d.type & CL_DEVICE_TYPE_CPU) && n && std::string(n) == "1";
}

void expect_resume_matches(double resumed, double noise, double tol, const std::string& what) {
  if (deterministic_runtime()) {
    EXPECT_EQ(noise, 0.0) << what << ": two uninterrupted runs differ on a deterministic runtime";
    EXPECT_EQ(resumed, 0.0) << what << ": the resumed run differs from the uninterrupted one";
  } else {
    EXPECT_LE(resumed, std::max(tol, 10 * noise)) << what << ", noise floor " << noise;
  }
}

namespace {
struct TempRoot {
  std::filesystem::path path;
  TempRoot() {
    path = std::filesystem::temp_directory_path() /
           ("skirt-test-" + std::to_string(static_cast<long>(::getpid())) + "-" + std::to_string(std::rand()));
    std::filesystem::create_directories(path);
  }
  ~TempRoot() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};
}  // namespace

std::string temp_dir() {
  static TempRoot root;
  static int counter = 0;
  auto p = root.path / std::to_string(counter++);
  std::filesystem::create_directories(p);
  return p.string();
}

std::vector<float> random_floats(size_t n, uint32_t seed, float lo, float hi) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(gen);
  return v;
}

std::string data_dir() {
  if (const char* d = std::getenv("SKIRT_TEST_DATA")) return d;
  return std::string(SKIRT_SOURCE_DIR) + "/tests/data";
}

}  // namespace skirt::test
