// program_cache.hpp: the on-disk cache of compiled OpenCL program binaries. The key is SHA-256 of
// (source, build options, device name, driver version, platform version, cache format version); a
// binary is written to a temp file and renamed, so concurrent processes never see a partial file.
// The cache turns itself off (never throws) when its folder cannot be created or written.
#pragma once

#include <string>
#include <vector>

namespace skirt {

struct DeviceInfo;

class ProgramCache {
 public:
  // dir: the folder (programs go in dir/programs); "" or "off" disables the cache.
  explicit ProgramCache(const std::string& dir);

  bool enabled() const { return enabled_; }
  const std::string& dir() const { return dir_; }
  const std::string& disabled_reason() const { return reason_; }

  static std::string key(const std::string& source, const std::string& options, const DeviceInfo& device);
  bool load(const std::string& key, std::vector<unsigned char>& binary);
  void store(const std::string& key, const std::vector<unsigned char>& binary);

  int hits = 0, misses = 0, stores = 0;

 private:
  std::string path(const std::string& key) const;
  bool enabled_ = false;
  std::string dir_, reason_;
};

// The folder the runtime uses for its caches: `requested` if set, else SKIRT_CACHE_DIR, else
// $XDG_CACHE_HOME/skirt, else $HOME/.cache/skirt. Returns "" when any of them says "off" or "0".
std::string resolve_cache_dir(const std::string& requested);

}  // namespace skirt
