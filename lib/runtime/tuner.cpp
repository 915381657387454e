// tuner.cpp: the `skirt tune` engine over CLBlast's tuning API.
#include "runtime/tuner.hpp"

#include <clblast.h>

#include <algorithm>

#include "runtime/gemm.hpp"
#include "runtime/gemm_selftest.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

namespace {

void step(const TuneOptions& o, const std::string& stage, double f, const std::string& msg) {
  if (o.progress && !o.progress(stage, f, msg)) fail(ErrorCode::kCancelled, "tuning cancelled at " + stage);
}

using Tuner = clblast::StatusCode (*)(cl_command_queue*, size_t, size_t, double,
                                      std::unordered_map<std::string, size_t>&);

}  // namespace

TuneResult tune_device(Runtime& rt, const TuneOptions& o) {
  require(o.fraction > 0 && o.fraction <= 1, ErrorCode::kInvalidArgument, "tune: fraction must be in (0, 1]");
  require(!rt.cache_dir().empty(), ErrorCode::kInvalidArgument,
          "tune: the cache folder is off (SKIRT_CACHE_DIR=off); tuning results need somewhere to live");
  TuneResult res;
  // Before and after compare CLBlast's parameters: keep gemm()'s CPU kernel route out of both.
  struct CpuKernelOff {
    GemmCpuKernel old = gemm_cpu_kernel();
    CpuKernelOff() { gemm_set_cpu_kernel(GemmCpuKernel::kNever); }
    ~CpuKernelOff() { gemm_set_cpu_kernel(old); }
  } cpu_kernel_off;
  const size_t bench_m = 16384;
  step(o, "baseline", 0.0, "measuring the GEMM entry in force");
  res.before_gflops = measure_gemm(rt, bench_m, o.n, o.k, 5).gflops;

  TuningEntry e = rt.tuning();
  e.name = rt.info().device_name;
  std::unordered_map<std::string, size_t> p;
  step(o, "Xgemm", 0.05, "CLBlast Xgemm tuner (the long step)");
  // Xgemm is the kernel that matters: without its result there is nothing worth saving, so its failure is
  // an error (on Intel's CPU runtime it once failed and the run saved an entry without it, silently).
  const clblast::StatusCode xs = clblast::TuneXgemm<float>(rt.queue_ptr(), o.m, o.n, o.k, o.fraction, p);
  require(xs == clblast::StatusCode::kSuccess && !p.empty(), ErrorCode::kDevice,
          "tune: CLBlast's Xgemm tuner failed on " + rt.info().device_name + " (CLBlast status " +
              std::to_string(static_cast<int>(xs)) + "); nothing was saved (try a larger --fraction)");
  e.kernels["Xgemm"] = TuningParams(p.begin(), p.end());
  // The others only refine: a failure keeps the entry's parameters for that kernel and is reported.
  auto tuned = [&](const char* name, double frac, clblast::StatusCode st) {
    if (st == clblast::StatusCode::kSuccess && !p.empty()) {
      e.kernels[name] = TuningParams(p.begin(), p.end());
    } else {
      res.failed.push_back(name);
      step(o, name, frac,
           std::string("CLBlast's ") + name + " tuner failed (status " + std::to_string(static_cast<int>(st)) +
               "): its parameters stay as they were");
    }
  };
  step(o, "XgemmDirect", 0.7, "CLBlast XgemmDirect tuner");
  p.clear();
  tuned("XgemmDirect", 0.7, clblast::TuneXgemmDirect<float>(rt.queue_ptr(), 256, 256, 256, o.fraction, p));
  const std::pair<const char*, Tuner> small[] = {{"Copy", &clblast::TuneCopy<float>},
                                                 {"Pad", &clblast::TunePad<float>},
                                                 {"Transpose", &clblast::TuneTranspose<float>},
                                                 {"Padtranspose", &clblast::TunePadtranspose<float>}};
  double f = 0.8;
  for (const auto& [name, fn] : small) {
    step(o, name, f, std::string("CLBlast ") + name + " tuner");
    f += 0.04;
    p.clear();
    // Their search spaces are small (tens to hundreds of kernels): a larger share of each.
    tuned(name, f - 0.04, fn(rt.queue_ptr(), 1024, 1024, std::min(1.0, std::max(0.1, 10 * o.fraction)), p));
  }
  step(o, "verify", 0.97, "measuring the tuned parameters");
  const TuningEntry old = rt.tuning();
  apply_tuning(rt.info(), e);
  res.after_gflops = measure_gemm(rt, bench_m, o.n, o.k, 5).gflops;
  if (res.after_gflops > res.before_gflops) {
    e.source = "tuned";
    save_tuning(rt.cache_dir(), rt.info(), e);
    res.saved_path = tuning_file_path(rt.cache_dir(), rt.info());
    res.improved = true;
    rt.reload_tuning();
    res.entry = rt.tuning();
  } else {
    apply_tuning(rt.info(), old);  // keep what was faster
    res.entry = old;
  }
  step(o, "done", 1.0, res.improved ? "saved" : "kept the entry in force");
  return res;
}

}  // namespace skirt
