// fuzz_common.hpp: what every libFuzzer target shares: the rule for what counts as a bug (a crash, a
// sanitizer report, an escaped non-skirt exception or a kInternal error; skirt::Error of any other
// code is the expected answer to a bad file), a per-process temp file for readers that take a path,
// and the CRC fix-up that lets mutated skirt binary files get past their checksums.
#pragma once

#include <unistd.h>
#include <zlib.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "base/error.hpp"

namespace skirt_fuzz {

// What bug() throws when a handler is installed (tests/test_fuzz_regressions.cpp); deliberately not a
// std::exception, so no guarded() catches it on the way out.
struct FuzzBug {
  std::string message;
};
inline bool& bugs_throw() {
  static bool t = false;
  return t;
}

[[noreturn]] inline void bug(const char* kind, const std::string& what) {
  if (bugs_throw()) throw FuzzBug{std::string(kind) + ": " + what};
  std::fprintf(stderr, "\n[fuzz] BUG: %s: %s\n", kind, what.c_str());
  std::fflush(stderr);
  std::abort();
}

// Runs f(); a skirt::Error (other than kInternal) is a clean refusal, anything else is a bug.
template <class F>
void guarded(F&& f) {
  try {
    f();
  } catch (const skirt::Error& e) {
    if (e.code() == skirt::ErrorCode::kInternal) bug("kInternal error", e.what());
  } catch (const std::bad_alloc&) {
    bug("std::bad_alloc escaped", "an allocation sized from the input");
  } catch (const std::exception& e) {
    bug("non-skirt exception escaped", e.what());
  }
}

// A folder of this process's own under $TMPDIR (or /tmp), created once.
inline const std::string& scratch_dir() {
  static const std::string dir = [] {
    const char* t = std::getenv("TMPDIR");
    static std::string d = std::string(t && *t ? t : "/tmp") + "/skirt-fuzz-" + std::to_string(getpid());
    std::error_code ec;
    if (!std::filesystem::create_directories(d, ec) && ec) bug("setup", "cannot create the scratch folder");
    std::atexit([] {
      std::error_code e;
      std::filesystem::remove_all(d, e);
    });
    return d;
  }();
  return dir;
}

// Writes the input to scratch_dir()/name (overwritten per execution) and returns its path.
inline std::string write_temp(const std::string& name, const uint8_t* data, size_t size) {
  const std::string path = scratch_dir() + "/" + name;
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) bug("setup", "cannot write the temp file");
  if (size && std::fwrite(data, 1, size, f) != size) bug("setup", "short write of the temp file");
  std::fclose(f);
  return path;
}

inline uint32_t crc32_of(const unsigned char* p, size_t n) {
  return static_cast<uint32_t>(crc32(crc32(0L, Z_NULL, 0), p, static_cast<uInt>(n)));
}

// Rewrites the per-section and trailer CRC-32s of a skirt binary file (base/container.cpp: magic[8] u32
// version u32 count, per section u32 tag length, tag, u64 size, u32 crc, bytes; u32 trailer CRC) where
// the layout allows, so the fuzzer reaches the section parsers instead of the checksum test. The
// first input byte chooses: odd = fix up, even = leave as is (so damaged CRCs are still fuzzed).
inline std::vector<unsigned char> fix_binfile_crcs(const uint8_t* data, size_t size) {
  if (size == 0) return {};
  std::vector<unsigned char> b(data + 1, data + size);
  if ((data[0] & 1) == 0 || b.size() < 20) return b;
  auto get32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, &b[at], 4);
    return v;
  };
  size_t pos = 16;
  const size_t end = b.size() - 4;
  for (uint32_t s = 0, count = get32(12); s < count; ++s) {
    if (pos + 4 > end) break;
    const uint32_t tl = get32(pos);
    if (tl > 64 || pos + 4 + tl + 12 > end) break;
    pos += 4 + tl;
    uint64_t sz;
    std::memcpy(&sz, &b[pos], 8);
    if (sz > end - (pos + 12)) break;
    const uint32_t c = crc32_of(&b[pos + 12], sz);
    std::memcpy(&b[pos + 8], &c, 4);
    pos += 12 + sz;
  }
  const uint32_t t = crc32_of(b.data(), end);
  std::memcpy(&b[end], &t, 4);
  return b;
}

}  // namespace skirt_fuzz

// SKIRT_FUZZ_TARGET(name) { body over data, size }: defines skirt_fuzz::run_<name> and, unless
// SKIRT_FUZZ_NO_MAIN (the regression test includes the targets' sources), libFuzzer's entry point.
#ifdef SKIRT_FUZZ_NO_MAIN
#define SKIRT_FUZZ_MAIN(name)
#else
#define SKIRT_FUZZ_MAIN(name)                                               \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    skirt_fuzz::guarded([&] { skirt_fuzz::run_##name(data, size); });       \
    return 0;                                                               \
  }
#endif
#define SKIRT_FUZZ_TARGET(name)                      \
  namespace skirt_fuzz {                             \
  void run_##name(const uint8_t* data, size_t size); \
  }                                                  \
  SKIRT_FUZZ_MAIN(name)                              \
  void skirt_fuzz::run_##name(const uint8_t* data, size_t size)
