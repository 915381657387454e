// launch.cpp: the enqueue helper that enforces explicit, uniform work-groups.
#include "runtime/launch.hpp"

#include <chrono>
#include <string>

#include "runtime/phase_log.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

void enqueue(Runtime& rt, cl_kernel k, cl_uint dims, const size_t* global, const size_t* local) {
  size_t g[3], l[3];
  for (cl_uint d = 0; d < dims; ++d) {
    l[d] = local[d] == 0 ? 1 : local[d];
    g[d] = round_up(global[d] == 0 ? 1 : global[d], l[d]);
  }
  KernelLog* log = rt.kernel_log();
  if (!log) {
    cl_check(clEnqueueNDRangeKernel(rt.queue(), k, dims, nullptr, g, l, 0, nullptr, nullptr), "clEnqueueNDRangeKernel");
    return;
  }
  rt.finish();
  const auto t0 = std::chrono::steady_clock::now();
  cl_check(clEnqueueNDRangeKernel(rt.queue(), k, dims, nullptr, g, l, 0, nullptr, nullptr), "clEnqueueNDRangeKernel");
  rt.finish();
  char name[128] = {0};
  clGetKernelInfo(k, CL_KERNEL_FUNCTION_NAME, sizeof name - 1, name, nullptr);
  KernelLog::Entry& e = log->kernels[name];
  e.ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ++e.calls;
}

}  // namespace skirt
