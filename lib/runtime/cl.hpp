// cl.hpp: the one place that includes the OpenCL C headers, pinned to the OpenCL 1.2 API so skirt
// runs unchanged on every 1.2 device; plus a checked-call helper that names the failing call.
#pragma once

#ifndef CL_TARGET_OPENCL_VERSION
#define CL_TARGET_OPENCL_VERSION 120
#endif
#include <CL/cl.h>

#include <string>

#include "base/error.hpp"

namespace skirt {

// Human-readable name of an OpenCL error code ("CL_OUT_OF_RESOURCES (-5)").
std::string cl_error_name(cl_int err);

// Throws Error(kDevice or kOutOfMemory) naming `what` when err != CL_SUCCESS.
void cl_check(cl_int err, const char* what);

}  // namespace skirt
