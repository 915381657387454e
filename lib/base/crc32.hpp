// crc32.hpp: CRC-32 (ISO 3309 / ZIP / PNG polynomial, zlib's), the checksum of skirt's containers and of
// the ZIP entries it reads and writes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace skirt {

// CRC-32 of n bytes, continuing from crc (0 starts a new checksum); any n (zlib's own call takes 32 bits).
uint32_t crc32(const void* data, size_t n, uint32_t crc = 0);

}  // namespace skirt
