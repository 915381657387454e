// crc32.cpp: CRC-32 through zlib, fed in chunks that fit its 32-bit length.
#include "base/crc32.hpp"

#include <zlib.h>

namespace skirt {

uint32_t crc32(const void* data, size_t n, uint32_t crc) {
  const auto* p = static_cast<const unsigned char*>(data);
  uLong c = crc;
  constexpr size_t kChunk = size_t(1) << 30;
  while (n > 0) {
    const size_t take = n < kChunk ? n : kChunk;
    c = ::crc32(c, p, static_cast<uInt>(take));
    p += take;
    n -= take;
  }
  return static_cast<uint32_t>(c);
}

}  // namespace skirt
