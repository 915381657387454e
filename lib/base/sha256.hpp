// sha256.hpp: SHA-256 (FIPS 180-4), used to key the on-disk program and tuning caches.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace skirt {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, size_t bytes);
  void update(const std::string& s) { update(s.data(), s.size()); }
  std::string hex();  // finalises; 64 lowercase hex characters

 private:
  void block(const uint8_t* p);
  uint32_t h_[8];
  uint8_t buf_[64];
  size_t buf_len_ = 0;
  uint64_t total_ = 0;
};

inline std::string sha256_hex(const std::string& s) {
  Sha256 h;
  h.update(s);
  return h.hex();
}

}  // namespace skirt
