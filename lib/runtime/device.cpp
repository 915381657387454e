// device.cpp: OpenCL platform/device enumeration (thread-safe) and the selection rules of device.hpp.
#include "runtime/device.hpp"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <mutex>
#include <sstream>

namespace skirt {

namespace {

std::string platform_str(cl_platform_id p, cl_platform_info what) {
  size_t n = 0;
  if (clGetPlatformInfo(p, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return "";
  std::string s(n, '\0');
  clGetPlatformInfo(p, what, n, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

std::string device_str(cl_device_id d, cl_device_info what) {
  size_t n = 0;
  if (clGetDeviceInfo(d, what, 0, nullptr, &n) != CL_SUCCESS || n == 0) return "";
  std::string s(n, '\0');
  clGetDeviceInfo(d, what, n, s.data(), nullptr);
  while (!s.empty() && (s.back() == '\0' || s.back() == ' ')) s.pop_back();
  return s;
}

template <class T>
T device_val(cl_device_id d, cl_device_info what) {
  T v{};
  clGetDeviceInfo(d, what, sizeof(T), &v, nullptr);
  return v;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool is_index(const std::string& s, int& out) {
  if (s.empty() || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); })) return false;
  out = std::atoi(s.c_str());
  return true;
}

// Matches an env value (index or name substring) against a name and an index.
bool env_matches(const char* env, const std::string& name, int index) {
  if (!env || !*env) return true;
  int want = -1;
  if (is_index(env, want)) return want == index;
  return lower(name).find(lower(env)) != std::string::npos;
}

std::string describe(const std::vector<DeviceInfo>& all) {
  if (all.empty())
    return "no OpenCL platform found: install pocl-opencl-icd (apt-get install pocl-opencl-icd) or your GPU vendor's "
           "OpenCL driver";
  std::ostringstream os;
  os << "available devices:";
  for (const auto& d : all)
    os << "\n  platform " << d.platform_index << " (" << d.platform_name << ") device " << d.device_index << ": "
       << d.device_name << " [" << d.type_name() << "]";
  return os.str();
}

}  // namespace

std::string DeviceInfo::type_name() const {
  if (type & CL_DEVICE_TYPE_GPU) return "GPU";
  if (type & CL_DEVICE_TYPE_CPU) return "CPU";
  if (type & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
  return "other";
}

DeviceInfo query_device(cl_platform_id platform, cl_device_id device) {
  DeviceInfo i;
  i.platform = platform;
  i.device = device;
  i.platform_name = platform_str(platform, CL_PLATFORM_NAME);
  i.pocl = i.platform_name.find("Portable Computing Language") != std::string::npos;
  i.platform_vendor = platform_str(platform, CL_PLATFORM_VENDOR);
  i.platform_version = platform_str(platform, CL_PLATFORM_VERSION);
  i.device_name = device_str(device, CL_DEVICE_NAME);
  i.device_vendor = device_str(device, CL_DEVICE_VENDOR);
  i.device_version = device_str(device, CL_DEVICE_VERSION);
  i.driver_version = device_str(device, CL_DRIVER_VERSION);
  i.opencl_c_version = device_str(device, CL_DEVICE_OPENCL_C_VERSION);
  i.type = device_val<cl_device_type>(device, CL_DEVICE_TYPE);
  i.compute_units = device_val<cl_uint>(device, CL_DEVICE_MAX_COMPUTE_UNITS);
  i.max_work_group_size = device_val<size_t>(device, CL_DEVICE_MAX_WORK_GROUP_SIZE);
  i.global_mem_bytes = device_val<cl_ulong>(device, CL_DEVICE_GLOBAL_MEM_SIZE);
  i.local_mem_bytes = device_val<cl_ulong>(device, CL_DEVICE_LOCAL_MEM_SIZE);
  i.max_alloc_bytes = device_val<cl_ulong>(device, CL_DEVICE_MAX_MEM_ALLOC_SIZE);
  i.preferred_vector_width_float = device_val<cl_uint>(device, CL_DEVICE_PREFERRED_VECTOR_WIDTH_FLOAT);
  i.native_vector_width_float = device_val<cl_uint>(device, CL_DEVICE_NATIVE_VECTOR_WIDTH_FLOAT);
  i.fp64 = device_str(device, CL_DEVICE_EXTENSIONS).find("cl_khr_fp64") != std::string::npos;
  return i;
}

std::vector<DeviceInfo> enumerate_devices() {
  // ICD loaders and drivers (PoCL among them) initialise themselves on the first clGetPlatformIDs and
  // are not safe to enter from two threads then: concurrent skirt_context_create calls crashed or saw no
  // platform. Enumeration is rare and cheap, so it is serialised whole.
  static std::mutex enumeration;
  const std::lock_guard<std::mutex> lock(enumeration);
  std::vector<DeviceInfo> out;
  cl_uint np = 0;
  if (clGetPlatformIDs(0, nullptr, &np) != CL_SUCCESS || np == 0) return out;
  std::vector<cl_platform_id> ps(np);
  clGetPlatformIDs(np, ps.data(), nullptr);
  for (cl_uint p = 0; p < np; ++p) {
    cl_uint nd = 0;
    if (clGetDeviceIDs(ps[p], CL_DEVICE_TYPE_ALL, 0, nullptr, &nd) != CL_SUCCESS || nd == 0) continue;
    std::vector<cl_device_id> ds(nd);
    clGetDeviceIDs(ps[p], CL_DEVICE_TYPE_ALL, nd, ds.data(), nullptr);
    for (cl_uint d = 0; d < nd; ++d) {
      DeviceInfo i = query_device(ps[p], ds[d]);
      i.platform_index = static_cast<int>(p);
      i.device_index = static_cast<int>(d);
      out.push_back(std::move(i));
    }
  }
  return out;
}

DeviceInfo select_device(const DeviceSelector& sel) {
  const auto all = enumerate_devices();
  const char* env_p = sel.use_environment ? std::getenv("SKIRT_PLATFORM") : nullptr;
  const char* env_d = sel.use_environment ? std::getenv("SKIRT_DEVICE") : nullptr;
  std::vector<DeviceInfo> ok;
  for (const auto& d : all) {
    if (sel.platform_index >= 0 && d.platform_index != sel.platform_index) continue;
    if (sel.device_index >= 0 && d.device_index != sel.device_index) continue;
    if (!sel.name_substring.empty() && lower(d.device_name).find(lower(sel.name_substring)) == std::string::npos)
      continue;
    if (sel.type != 0 && !(d.type & sel.type)) continue;
    if (!env_matches(env_p, d.platform_name, d.platform_index)) continue;
    if (!env_matches(env_d, d.device_name, d.device_index)) continue;
    ok.push_back(d);
  }
  if (ok.empty()) {
    std::string why = all.empty() ? describe(all) : "no OpenCL device matches the request";
    if (env_p && *env_p && !all.empty() && std::none_of(all.begin(), all.end(), [&](const DeviceInfo& d) {
          return env_matches(env_p, d.platform_name, d.platform_index);
        }))
      why = std::string("no OpenCL platform matches SKIRT_PLATFORM=") + env_p +
            " (an index or a case-insensitive substring of the platform name)";
    if (env_p || env_d)
      why += std::string(" (SKIRT_PLATFORM=") + (env_p ? env_p : "") + ", SKIRT_DEVICE=" + (env_d ? env_d : "") + ")";
    if (!all.empty()) why += "; " + describe(all);
    fail(ErrorCode::kNoDevice, why);
  }
  // Default: the first GPU among the matches, else the first match.
  for (const auto& d : ok)
    if (d.type & CL_DEVICE_TYPE_GPU) return d;
  return ok.front();
}

}  // namespace skirt
