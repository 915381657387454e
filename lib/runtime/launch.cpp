// launch.cpp: the enqueue helper that enforces explicit, uniform work-groups.
#include "runtime/launch.hpp"

#include "runtime/runtime.hpp"

namespace skirt {

void enqueue(Runtime& rt, cl_kernel k, cl_uint dims, const size_t* global, const size_t* local) {
  size_t g[3], l[3];
  for (cl_uint d = 0; d < dims; ++d) {
    l[d] = local[d] == 0 ? 1 : local[d];
    g[d] = round_up(global[d] == 0 ? 1 : global[d], l[d]);
  }
  cl_check(clEnqueueNDRangeKernel(rt.queue(), k, dims, nullptr, g, l, 0, nullptr, nullptr), "clEnqueueNDRangeKernel");
}

}  // namespace skirt
