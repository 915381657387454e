// runtime.hpp: Runtime, one OpenCL device in use: its context and in-order queue, the kernel
// registry (embedded sources -> programs compiled once per define set, memory + disk caches), the
// GEMM tuning in force. Not thread-safe: use one Runtime per thread (or serialise access).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "runtime/buffer.hpp"
#include "runtime/cl.hpp"
#include "runtime/device.hpp"

namespace skirt {

class ProgramCache;
struct PhaseLog;
struct KernelLog;

// Runtime::scratch slots, one per purpose, named here so no two users share one by accident.
enum ScratchSlot : int {
  kScratchGemmSlices = 1,    // gemm(): partial products of a split inner dimension
  kScratchDummy = 2,         // a 64-byte buffer bound to absent optional kernel arguments
  kScratchGemmPackedB = 3,   // gemm(): op(B) packed into panels for the CPU kernel
  kScratchWgradA = 4,        // nn::outer_accumulate: point-major copy of the second operand
  kScratchWgradB = 5,        // nn::outer_accumulate: point-major copy of the first operand
  kScratchWgradT = 6,        // nn::outer_accumulate: the padded product before it is added
  kScratchConvCol = 7,       // nn convolutions: im2col columns (or their gradient)
  kScratchConvRows = 8,      // nn convolutions: a map as channel rows over the merged batch
  kScratchConvWeight = 9,    // nn stride-1 convolutions: the tap-flipped weight of the data gradient
  kScratchConvWgrad = 10,    // nn stride-1 convolutions: the weight gradient before it is flipped back
  kScratchRowPartials = 11,  // nn two-pass reductions: per-chunk partial sums (bias and narrow weight grads)
};
struct TuningEntry;

struct RuntimeOptions {
  // Folder of the on-disk program-binary cache and tuning results. "" = SKIRT_CACHE_DIR, else
  // $XDG_CACHE_HOME/skirt, else ~/.cache/skirt. "off" disables the disk cache.
  std::string cache_dir;
  bool profiling = false;    // create the queue with CL_QUEUE_PROFILING_ENABLE
  bool apply_tuning = true;  // apply the GEMM tuning database to CLBlast on creation
};

class Runtime {
 public:
  // Picks a device with `selector`, creates a context and an in-order queue.
  static std::unique_ptr<Runtime> create(const DeviceSelector& selector, const RuntimeOptions& options = {});
  // Uses a host application's context and queue; both are retained here and released on destruction.
  static std::unique_ptr<Runtime> wrap(cl_context context, cl_command_queue queue, const RuntimeOptions& options = {});
  ~Runtime();
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  cl_context context() const { return context_; }
  cl_device_id device() const { return info_.device; }
  cl_command_queue queue() const { return queue_; }
  cl_command_queue* queue_ptr() { return &queue_; }
  const DeviceInfo& info() const { return info_; }
  const RuntimeOptions& options() const { return options_; }

  // The kernel `kernel` of program kernels/<program>.cl built with `defines` (e.g. "-DWIDTH=256").
  // Compiled once per (program, defines) and cached; the returned handle is owned by the Runtime.
  cl_kernel kernel(const std::string& program, const std::string& kernel, const std::string& defines = "");

  // Builds (or loads from cache) every embedded program with no defines; returns their names.
  std::vector<std::string> build_all_programs();

  // Blocks until the queue is empty.
  void finish();

  // A reusable device scratch buffer of at least `bytes` (per slot; contents are not preserved when
  // it grows). For temporaries inside one call, e.g. GEMM partial products.
  Buffer& scratch(int slot, size_t bytes);
  // m, or a small placeholder buffer to bind where an optional buffer argument is absent (null).
  cl_mem or_dummy(cl_mem m) { return m ? m : scratch(kScratchDummy, 64).mem(); }

  // Resolved cache folder ("" when the disk cache is off) and the program cache statistics.
  std::string cache_dir() const;
  ProgramCache& program_cache() { return *cache_; }

  // The GEMM tuning entry applied to this device (name, source "built-in"/"tuned"/"none", params).
  const TuningEntry& tuning() const { return *tuning_; }
  // Re-reads and applies tuning (after `skirt tune` wrote a new file).
  void reload_tuning();

  // Per-phase timing of benchmarks (runtime/phase_log.hpp); null (the default) turns it off.
  void set_phase_log(PhaseLog* log) { phase_log_ = log; }
  PhaseLog* phase_log() const { return phase_log_; }
  // Per-kernel timing (runtime/phase_log.hpp); null (the default) turns it off.
  void set_kernel_log(KernelLog* log) { kernel_log_ = log; }
  KernelLog* kernel_log() const { return kernel_log_; }

 private:
  Runtime() = default;
  void init_common();
  cl_program program(const std::string& program, const std::string& defines);

  DeviceInfo info_;
  RuntimeOptions options_;
  cl_context context_ = nullptr;
  cl_command_queue queue_ = nullptr;
  std::unique_ptr<ProgramCache> cache_;
  std::unique_ptr<TuningEntry> tuning_;
  std::map<std::string, cl_program> programs_;  // key: program + '\n' + defines
  PhaseLog* phase_log_ = nullptr;
  KernelLog* kernel_log_ = nullptr;
  std::map<std::string, cl_kernel> kernels_;  // key: program + '\n' + defines + '\n' + kernel
  std::map<int, std::unique_ptr<Buffer>> scratch_;
};

}  // namespace skirt
