// common.cl: prepended to every skirt program. Generic helpers only; keep it small.
// Every kernel is fp32 OpenCL C 1.2 and guards its tail, because launches round the global size up.
#ifndef SKIRT_COMMON_CL
#define SKIRT_COMMON_CL
#define SKIRT_GUARD(i, n) \
  if ((i) >= (n)) return

// Float atomic add by compare-and-swap (OpenCL 1.2 has only integer atomics). The order of concurrent
// adds is unspecified, so sums through it are not bitwise reproducible.
inline void skirt_atomic_add_f(volatile __global float* p, float v) {
  union {
    unsigned int u;
    float f;
  } old, upd;
  do {
    old.f = *p;
    upd.f = old.f + v;
  } while (atomic_cmpxchg((volatile __global unsigned int*)p, old.u, upd.u) != old.u);
}

// Sum of v over the work-group (dimension 0; a power-of-two local size), in a fixed tree order, so
// repeatable run to run. Every work-item must call it; all get the total, and s (one float per
// work-item) may be reused after it returns.
inline float skirt_group_sum(__local float* s, float v) {
  const uint lid = get_local_id(0);
  s[lid] = v;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint o = get_local_size(0) / 2; o > 0; o >>= 1) {
    if (lid < o) s[lid] += s[lid + o];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  const float total = s[0];
  barrier(CLK_LOCAL_MEM_FENCE);
  return total;
}
#endif
