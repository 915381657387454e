// common.cl: prepended to every skirt program. Generic helpers only; keep it small.
// Every kernel is fp32 OpenCL C 1.2 and guards its tail, because launches round the global size up.
#ifndef SKIRT_COMMON_CL
#define SKIRT_COMMON_CL
#define SKIRT_GUARD(i, n) \
  if ((i) >= (n)) return
#endif
