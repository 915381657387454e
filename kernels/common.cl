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
#endif
