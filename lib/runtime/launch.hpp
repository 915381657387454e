// launch.hpp: kernel argument binding and enqueue. Every launch passes an explicit local size and a
// global size rounded up to a multiple of it (PoCL 3.1 picks poor sizes and rejects non-uniform
// groups), so kernels must guard their tail with `if (gid >= n) return;`.
#pragma once

#include <array>
#include <cstddef>
#include <type_traits>

#include "runtime/buffer.hpp"
#include "runtime/cl.hpp"

namespace skirt {

class Runtime;

// A __local argument of `bytes` bytes.
struct LocalMem {
  size_t bytes;
};

inline size_t round_up(size_t n, size_t m) { return (n + m - 1) / m * m; }
inline size_t div_up(size_t n, size_t m) { return (n + m - 1) / m; }

namespace detail {
inline void set_arg(cl_kernel k, cl_uint i, const Buffer& b) {
  cl_mem m = b.mem();
  cl_check(clSetKernelArg(k, i, sizeof(cl_mem), &m), "clSetKernelArg(buffer)");
}
inline void set_arg(cl_kernel k, cl_uint i, cl_mem m) {
  cl_check(clSetKernelArg(k, i, sizeof(cl_mem), &m), "clSetKernelArg(cl_mem)");
}
inline void set_arg(cl_kernel k, cl_uint i, LocalMem l) {
  cl_check(clSetKernelArg(k, i, l.bytes, nullptr), "clSetKernelArg(local)");
}
template <class T>
inline void set_arg(cl_kernel k, cl_uint i, const T& v) {
  static_assert(std::is_trivially_copyable<T>::value, "kernel scalar arguments must be POD");
  static_assert(!std::is_same<T, size_t>::value && !std::is_same<T, long>::value && !std::is_same<T, double>::value,
                "pass cl_int/cl_uint/cl_float (or int/unsigned/float), not size_t/long/double");
  cl_check(clSetKernelArg(k, i, sizeof(T), &v), "clSetKernelArg(scalar)");
}
}  // namespace detail

// Binds args in order: Buffer, cl_mem, LocalMem, or 32-bit scalars / cl_floatN structs.
template <class... Args>
void set_args(cl_kernel k, const Args&... args) {
  cl_uint i = 0;
  (detail::set_arg(k, i++, args), ...);
}

// Enqueues k over `global` work-items (per dimension, rounded up to `local`) in `dims` dimensions.
void enqueue(Runtime& rt, cl_kernel k, cl_uint dims, const size_t* global, const size_t* local);

// One-line launches: 1-D, 2-D and 3-D.
inline void launch1d(Runtime& rt, cl_kernel k, size_t n, size_t local = 64) {
  size_t g = n, l = local;
  enqueue(rt, k, 1, &g, &l);
}
inline void launch2d(Runtime& rt, cl_kernel k, size_t n0, size_t n1, size_t l0, size_t l1) {
  size_t g[2] = {n0, n1}, l[2] = {l0, l1};
  enqueue(rt, k, 2, g, l);
}
inline void launch3d(Runtime& rt, cl_kernel k, std::array<size_t, 3> n, std::array<size_t, 3> l) {
  enqueue(rt, k, 3, n.data(), l.data());
}

}  // namespace skirt
