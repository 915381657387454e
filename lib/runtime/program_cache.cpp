// program_cache.cpp: the on-disk program-binary cache (see program_cache.hpp for the key and rules).
#include "runtime/program_cache.hpp"

#include <cstdlib>
#include <filesystem>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "runtime/device.hpp"

namespace skirt {

namespace {
constexpr const char* kCacheFormat = "skirt-program-cache-v1";
}

std::string resolve_cache_dir(const std::string& requested) {
  std::string d = requested;
  if (d.empty())
    if (const char* e = std::getenv("SKIRT_CACHE_DIR")) d = e;
  if (d == "off" || d == "0" || d == "OFF") return "";
  if (d.empty()) {
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
      d = std::string(x) + "/skirt";
    else if (const char* h = std::getenv("HOME"); h && *h)
      d = std::string(h) + "/.cache/skirt";
  }
  return d;
}

ProgramCache::ProgramCache(const std::string& dir) : dir_(dir) {
  if (dir.empty() || dir == "off") {
    reason_ = "disabled";
    return;
  }
  const std::string pdir = dir + "/programs";
  if (!make_dirs(pdir)) {
    reason_ = "cannot create " + pdir;
    return;
  }
  // Probe writability once, so a read-only folder turns the cache off instead of failing later.
  try {
    write_file_atomic(pdir + "/.probe", "ok", 2);
    std::error_code ec;
    std::filesystem::remove(pdir + "/.probe", ec);
  } catch (const std::exception& e) {
    reason_ = std::string("cannot write: ") + e.what();
    return;
  }
  enabled_ = true;
}

std::string ProgramCache::key(const std::string& source, const std::string& options, const DeviceInfo& d) {
  Sha256 h;
  for (const std::string* s : {&source, &options, &d.device_name, &d.driver_version, &d.platform_version}) {
    h.update(*s);
    h.update("\0", 1);
  }
  h.update(kCacheFormat);
  return h.hex();
}

std::string ProgramCache::path(const std::string& key) const { return dir_ + "/programs/" + key + ".bin"; }

bool ProgramCache::load(const std::string& key, std::vector<unsigned char>& binary) {
  if (!enabled_) return false;
  try {
    binary = read_file(path(key));  // absent, not a regular file or unreadable: a miss
  } catch (const Error&) {
    binary.clear();
  }
  if (binary.empty()) {
    ++misses;
    return false;
  }
  ++hits;
  return true;
}

void ProgramCache::store(const std::string& key, const std::vector<unsigned char>& binary) {
  if (!enabled_ || binary.empty()) return;
  try {
    write_file_atomic(path(key), binary.data(), binary.size());
    ++stores;
  } catch (const std::exception& e) {
    enabled_ = false;  // a full disk or a removed folder: stop trying, keep running
    reason_ = e.what();
  }
}

}  // namespace skirt
