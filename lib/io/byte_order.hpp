// byte_order.hpp: little/big-endian loads and stores of trivially copyable values at any alignment,
// independent of the host's byte order. Shared by the binary readers and writers of lib/io.
#pragma once

#include <algorithm>
#include <cstring>

namespace skirt::io {

constexpr bool kHostLittleEndian = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

template <class T>
inline T load_bytes(const unsigned char* p, bool little_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (little_endian != kHostLittleEndian) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <class T>
inline void store_bytes(unsigned char* p, T v, bool little_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (little_endian != kHostLittleEndian) std::reverse(b, b + sizeof(T));
  std::memcpy(p, b, sizeof(T));
}

template <class T>
inline T load_le(const unsigned char* p) {
  return load_bytes<T>(p, true);
}
template <class T>
inline void store_le(unsigned char* p, T v) {
  store_bytes<T>(p, v, true);
}

}  // namespace skirt::io
