// device.hpp: OpenCL platform and device discovery and selection (by index, name substring, type;
// SKIRT_PLATFORM / SKIRT_DEVICE environment overrides; default: first GPU, else first device).
#pragma once

#include <string>
#include <vector>

#include "runtime/cl.hpp"

namespace skirt {

struct DeviceInfo {
  int platform_index = -1;
  int device_index = -1;  // index within its platform
  cl_platform_id platform = nullptr;
  cl_device_id device = nullptr;
  std::string platform_name, platform_vendor, platform_version;
  std::string device_name, device_vendor, device_version, driver_version, opencl_c_version;
  cl_device_type type = 0;
  cl_uint compute_units = 0;
  size_t max_work_group_size = 0;
  cl_ulong global_mem_bytes = 0, local_mem_bytes = 0, max_alloc_bytes = 0;
  cl_uint preferred_vector_width_float = 0;
  cl_uint native_vector_width_float = 0;  // the ISA's register width (Intel's CPU runtime prefers 1, native 8)
  bool fp64 = false;
  bool pocl = false;              // the platform is PoCL (its name, read once at enumeration; hot paths test this)
  std::string type_name() const;  // "GPU", "CPU", "accelerator", "other"
};

// How to pick a device. Fields left at their defaults do not constrain the choice.
struct DeviceSelector {
  int platform_index = -1;      // -1: any platform
  int device_index = -1;        // -1: any device (index within the chosen platform)
  std::string name_substring;   // case-insensitive substring of the device name ("" = any)
  cl_device_type type = 0;      // CL_DEVICE_TYPE_GPU/CPU/...; 0 = any
  bool use_environment = true;  // apply SKIRT_PLATFORM / SKIRT_DEVICE on top of the fields above
};

// Every device of every platform; an empty list when no ICD is installed (never throws for that).
std::vector<DeviceInfo> enumerate_devices();

// Reads the properties of one device.
DeviceInfo query_device(cl_platform_id platform, cl_device_id device);

// Picks a device. SKIRT_PLATFORM and SKIRT_DEVICE take an index or a name substring each.
// Throws kNoDevice with a message that lists what exists and how to install PoCL.
DeviceInfo select_device(const DeviceSelector& selector);

}  // namespace skirt
