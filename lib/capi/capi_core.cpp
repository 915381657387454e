// capi_core.cpp: version, status strings, per-thread errors and device enumeration of the C API.
#include <atomic>
#include <cstring>

#include "capi_internal.hpp"
#include "runtime/device.hpp"

static_assert(SKIRT_ERROR_INTERNAL == static_cast<int>(skirt::ErrorCode::kInternal), "status mirror out of sync");
static_assert(SKIRT_ERROR_BUILD == static_cast<int>(skirt::ErrorCode::kBuild), "status mirror out of sync");
static_assert(SKIRT_ERROR_INVALID_VALUE == static_cast<int>(skirt::ErrorCode::kInvalidValue), "status mirror");

namespace skirt::capi {

namespace {
thread_local std::string t_last_error;
}

skirt_status record(skirt_context* ctx, skirt_status s, const std::string& message) {
  t_last_error = message;
  if (ctx) ctx->last_error = message;
  return s;
}

void clear(skirt_context* ctx) {
  t_last_error.clear();
  if (ctx) ctx->last_error.clear();
}

void copy_out(const std::string& s, char* buf, size_t capacity, size_t* needed) {
  if (capacity > 0) need(buf, "buf");
  if (needed) *needed = s.size() + 1;
  if (capacity == 0) return;
  const size_t n = std::min(capacity - 1, s.size());
  std::memcpy(buf, s.data(), n);
  buf[n] = '\0';
  if (n < s.size())
    skirt::fail(skirt::ErrorCode::kInvalidSize,
                "buffer too small: need " + std::to_string(s.size() + 1) + " bytes, got " + std::to_string(capacity));
}

uint64_t next_serial() {
  static std::atomic<uint64_t> n{0};
  return ++n;
}

void check_struct(uint32_t struct_size, size_t min_size, const char* what) {
  if (struct_size < min_size)
    skirt::fail(skirt::ErrorCode::kInvalidArgument,
                std::string(what) + ".struct_size is " + std::to_string(struct_size) + ", expected at least " +
                    std::to_string(min_size) + ": call the matching *_init function first");
}

}  // namespace skirt::capi

using namespace skirt::capi;

extern "C" {

SKIRT_API int skirt_version_major(void) { return SKIRT_VERSION_MAJOR; }
SKIRT_API int skirt_version_minor(void) { return SKIRT_VERSION_MINOR; }
SKIRT_API int skirt_version_patch(void) { return SKIRT_VERSION_PATCH; }
SKIRT_API const char* skirt_version_string(void) { return SKIRT_VERSION_STRING; }

SKIRT_API const char* skirt_status_string(skirt_status s) {
  switch (enum_int(s)) {  // any integer a C caller passes; unknown ones fall through below
    case SKIRT_OK:
      return "success";
    case SKIRT_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case SKIRT_ERROR_INVALID_SIZE:
      return "invalid size";
    case SKIRT_ERROR_INVALID_VALUE:
      return "invalid value (NaN or Inf)";
    case SKIRT_ERROR_IO:
      return "input/output error";
    case SKIRT_ERROR_FORMAT:
      return "malformed or damaged file";
    case SKIRT_ERROR_VERSION:
      return "file from a newer version of skirt";
    case SKIRT_ERROR_NO_DEVICE:
      return "no OpenCL device";
    case SKIRT_ERROR_DEVICE:
      return "OpenCL device error";
    case SKIRT_ERROR_BUILD:
      return "kernel build failed";
    case SKIRT_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case SKIRT_ERROR_CANCELLED:
      return "cancelled";
    case SKIRT_ERROR_UNSUPPORTED:
      return "unsupported";
    case SKIRT_ERROR_INTERNAL:
      return "internal error";
  }
  return "unknown status";
}

SKIRT_API const char* skirt_last_error(void) { return t_last_error.c_str(); }

SKIRT_API void skirt_device_info_init(skirt_device_info* info) {
  if (!zero_init(info)) return;
  info->platform_index = info->device_index = -1;
}

SKIRT_API skirt_status skirt_device_count(size_t* count) {
  return guard(nullptr, [&] {
    need(count, "count");
    *count = skirt::enumerate_devices().size();
  });
}

}  // extern "C"

namespace skirt::capi {
void fill_device_info(const skirt::DeviceInfo& d, skirt_device_info* info) {
  check_struct(info->struct_size, sizeof(skirt_device_info), "skirt_device_info");
  info->platform_index = d.platform_index;
  info->device_index = d.device_index;
  info->type = (d.type & CL_DEVICE_TYPE_GPU)           ? SKIRT_DEVICE_GPU
               : (d.type & CL_DEVICE_TYPE_CPU)         ? SKIRT_DEVICE_CPU
               : (d.type & CL_DEVICE_TYPE_ACCELERATOR) ? SKIRT_DEVICE_ACCELERATOR
                                                       : SKIRT_DEVICE_ANY;
  copy_str(info->platform_name, d.platform_name);
  copy_str(info->platform_version, d.platform_version);
  copy_str(info->device_name, d.device_name);
  copy_str(info->device_vendor, d.device_vendor);
  copy_str(info->device_version, d.device_version);
  copy_str(info->driver_version, d.driver_version);
  info->compute_units = d.compute_units;
  info->global_mem_bytes = d.global_mem_bytes;
  info->max_alloc_bytes = d.max_alloc_bytes;
  info->max_work_group_size = d.max_work_group_size;
  info->fp64 = d.fp64 ? 1 : 0;
}
}  // namespace skirt::capi

extern "C" SKIRT_API skirt_status skirt_device_get(size_t index, skirt_device_info* info) {
  return guard(nullptr, [&] {
    need(info, "info");
    const auto all = skirt::enumerate_devices();
    if (index >= all.size())
      skirt::fail(skirt::ErrorCode::kInvalidArgument, "device index " + std::to_string(index) + " out of range (" +
                                                          std::to_string(all.size()) + " devices)");
    fill_device_info(all[index], info);
  });
}
