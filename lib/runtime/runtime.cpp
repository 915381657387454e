// runtime.cpp: Runtime creation (own or borrowed context/queue), the kernel registry with its memory
// and disk caches, and tuning application.
#include "runtime/runtime.hpp"

#include <algorithm>

#include "runtime/embedded_kernels.hpp"
#include "runtime/program_cache.hpp"
#include "runtime/tuning.hpp"

namespace skirt {

namespace {

constexpr const char* kBaseOptions = "-cl-std=CL1.2 -cl-mad-enable";

std::string build_log(cl_program p, cl_device_id d) {
  size_t n = 0;
  clGetProgramBuildInfo(p, d, CL_PROGRAM_BUILD_LOG, 0, nullptr, &n);
  std::string log(n, '\0');
  if (n) clGetProgramBuildInfo(p, d, CL_PROGRAM_BUILD_LOG, n, log.data(), nullptr);
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log;
}

std::vector<unsigned char> program_binary(cl_program p) {
  size_t size = 0;
  if (clGetProgramInfo(p, CL_PROGRAM_BINARY_SIZES, sizeof(size), &size, nullptr) != CL_SUCCESS || size == 0) return {};
  std::vector<unsigned char> bin(size);
  unsigned char* ptr = bin.data();
  if (clGetProgramInfo(p, CL_PROGRAM_BINARIES, sizeof(ptr), &ptr, nullptr) != CL_SUCCESS) return {};
  return bin;
}

// common.cl, then the files named by "//@requires <stem>" lines of `name` (recursively, once each),
// then `name`: OpenCL C has no include path for embedded sources, so shared helpers come this way.
void append_with_requires(const std::string& name, std::vector<std::string>& seen, std::string& out) {
  if (std::find(seen.begin(), seen.end(), name) != seen.end()) return;
  seen.push_back(name);
  const std::string src = kernel_source(name);
  const std::string tag = "//@requires ";
  for (size_t pos = 0; pos < src.size();) {  // only lines that start with the tag
    if (src.compare(pos, tag.size(), tag) == 0) {
      const size_t b = pos + tag.size(), e = src.find_first_of(" \r\n", b);
      append_with_requires(src.substr(b, e == std::string::npos ? std::string::npos : e - b), seen, out);
    }
    const size_t nl = src.find('\n', pos);
    pos = nl == std::string::npos ? src.size() : nl + 1;
  }
  out += src + "\n";
}

std::string program_source(const std::string& name) {
  std::vector<std::string> seen;
  std::string out;
  append_with_requires("common", seen, out);
  append_with_requires(name, seen, out);
  return out;
}

}  // namespace

std::unique_ptr<Runtime> Runtime::create(const DeviceSelector& selector, const RuntimeOptions& options) {
  std::unique_ptr<Runtime> rt(new Runtime());
  rt->options_ = options;
  rt->info_ = select_device(selector);
  cl_int err = CL_SUCCESS;
  cl_context_properties props[] = {CL_CONTEXT_PLATFORM, reinterpret_cast<cl_context_properties>(rt->info_.platform), 0};
  rt->context_ = clCreateContext(props, 1, &rt->info_.device, nullptr, nullptr, &err);
  cl_check(err, "clCreateContext");
  const cl_command_queue_properties qp = options.profiling ? CL_QUEUE_PROFILING_ENABLE : 0;
  rt->queue_ = clCreateCommandQueue(rt->context_, rt->info_.device, qp, &err);
  cl_check(err, "clCreateCommandQueue");
  rt->init_common();
  return rt;
}

std::unique_ptr<Runtime> Runtime::wrap(cl_context context, cl_command_queue queue, const RuntimeOptions& options) {
  require(context != nullptr && queue != nullptr, ErrorCode::kInvalidArgument,
          "Runtime::wrap needs a cl_context and a cl_command_queue");
  cl_device_id dev = nullptr;
  cl_check(clGetCommandQueueInfo(queue, CL_QUEUE_DEVICE, sizeof(dev), &dev, nullptr), "clGetCommandQueueInfo");
  cl_context qctx = nullptr;
  cl_check(clGetCommandQueueInfo(queue, CL_QUEUE_CONTEXT, sizeof(qctx), &qctx, nullptr), "clGetCommandQueueInfo");
  require(qctx == context, ErrorCode::kInvalidArgument, "the command queue does not belong to the given context");
  cl_platform_id plat = nullptr;
  cl_check(clGetDeviceInfo(dev, CL_DEVICE_PLATFORM, sizeof(plat), &plat, nullptr), "clGetDeviceInfo");
  std::unique_ptr<Runtime> rt(new Runtime());
  rt->options_ = options;
  rt->info_ = query_device(plat, dev);
  for (const auto& d : enumerate_devices())
    if (d.device == dev) rt->info_.platform_index = d.platform_index, rt->info_.device_index = d.device_index;
  cl_check(clRetainContext(context), "clRetainContext");
  rt->context_ = context;
  if (clRetainCommandQueue(queue) != CL_SUCCESS) {
    clReleaseContext(context);
    rt->context_ = nullptr;
    fail(ErrorCode::kDevice, "clRetainCommandQueue failed");
  }
  rt->queue_ = queue;
  rt->init_common();
  return rt;
}

void Runtime::init_common() {
  cache_ = std::make_unique<ProgramCache>(resolve_cache_dir(options_.cache_dir));
  tuning_ = std::make_unique<TuningEntry>();
  if (options_.apply_tuning) reload_tuning();
}

void Runtime::reload_tuning() {
  *tuning_ = resolve_tuning(cache_->enabled() ? cache_->dir() : "", info_);
  apply_tuning(info_, *tuning_);
}

Buffer& Runtime::scratch(int slot, size_t bytes) {
  auto& b = scratch_[slot];
  if (!b || b->bytes() < bytes) {
    b.reset();  // free the old one first: scratch may be large
    b = std::make_unique<Buffer>(*this, bytes);
  }
  return *b;
}

Runtime::~Runtime() {
  scratch_.clear();
  for (auto& [k, v] : kernels_) clReleaseKernel(v);
  for (auto& [k, v] : programs_) clReleaseProgram(v);
  if (queue_) {
    clFinish(queue_);
    clReleaseCommandQueue(queue_);
  }
  if (context_) clReleaseContext(context_);
}

std::string Runtime::cache_dir() const { return cache_->enabled() ? cache_->dir() : ""; }

void Runtime::finish() { cl_check(clFinish(queue_), "clFinish"); }

cl_program Runtime::program(const std::string& name, const std::string& defines) {
  const std::string pkey = name + "\n" + defines;
  if (auto it = programs_.find(pkey); it != programs_.end()) return it->second;

  const std::string source = program_source(name);
  const std::string options = std::string(kBaseOptions) + (defines.empty() ? "" : " " + defines);
  const std::string key = ProgramCache::key(source, options, info_);
  cl_int err = CL_SUCCESS;
  cl_program prog = nullptr;

  // Disk cache first; any failure to load a binary falls back to compiling the source.
  std::vector<unsigned char> bin;
  if (cache_->load(key, bin)) {
    const unsigned char* ptr = bin.data();
    const size_t size = bin.size();
    cl_int status = CL_SUCCESS;
    prog = clCreateProgramWithBinary(context_, 1, &info_.device, &size, &ptr, &status, &err);
    if (err != CL_SUCCESS || status != CL_SUCCESS ||
        clBuildProgram(prog, 1, &info_.device, options.c_str(), nullptr, nullptr) != CL_SUCCESS) {
      if (prog) clReleaseProgram(prog);
      prog = nullptr;
    }
  }
  if (!prog) {
    const char* src = source.c_str();
    const size_t len = source.size();
    prog = clCreateProgramWithSource(context_, 1, &src, &len, &err);
    cl_check(err, "clCreateProgramWithSource");
    err = clBuildProgram(prog, 1, &info_.device, options.c_str(), nullptr, nullptr);
    if (err != CL_SUCCESS) {
      const std::string log = build_log(prog, info_.device);
      clReleaseProgram(prog);
      fail(ErrorCode::kBuild, "kernels/" + name + ".cl failed to build (" + cl_error_name(err) + ") with options '" +
                                  options + "' on " + info_.device_name + ". Build log:\n" + log);
    }
    cache_->store(key, program_binary(prog));
  }
  programs_[pkey] = prog;
  return prog;
}

cl_kernel Runtime::kernel(const std::string& prog_name, const std::string& kernel_name, const std::string& defines) {
  const std::string kkey = prog_name + "\n" + defines + "\n" + kernel_name;
  if (auto it = kernels_.find(kkey); it != kernels_.end()) return it->second;
  cl_program prog = program(prog_name, defines);
  cl_int err = CL_SUCCESS;
  cl_kernel k = clCreateKernel(prog, kernel_name.c_str(), &err);
  if (err != CL_SUCCESS)
    fail(err == CL_INVALID_KERNEL_NAME ? ErrorCode::kInvalidArgument : ErrorCode::kDevice,
         "kernel '" + kernel_name + "' not found in kernels/" + prog_name + ".cl (" + cl_error_name(err) + ")");
  kernels_[kkey] = k;
  return k;
}

std::vector<std::string> Runtime::build_all_programs() {
  std::vector<std::string> names;
  for (const auto& n : kernel_program_names()) {
    if (n == "common") continue;
    program(n, "");
    names.push_back(n);
  }
  return names;
}

}  // namespace skirt
