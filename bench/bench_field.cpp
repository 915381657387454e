// bench_field.cpp: the LBS field on the reference grid (128 x 128 x 51) for the procedural body (~7k
// vertices, 14k faces, 24 joints): diffusion (BVH, 2 threads) and smoothing timed apart, the whole
// LbsField::build, and one smoother pass against the memory-bandwidth bound, with a STREAM triad on the
// same device measured in the same run. Wall-clock per iteration, queue finished (UseRealTime).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <stdexcept>
#include <vector>

#include "bench_support.hpp"
#include "body/procedural_body.hpp"
#include "field/diffusion.hpp"
#include "field/lbs_field.hpp"
#include "field/smoother.hpp"
#include "field/smoother_device.hpp"
#include "runtime/buffer.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace {

using namespace skirt;
using skirt::bench::rt;
using namespace skirt::field;

const body::BodyModel& body_model() {
  static const body::BodyModel b = body::make_procedural_body();
  return b;
}
const DiffusedField& diffused() {
  static const DiffusedField d = diffuse_weights(body_model(), GridSpec{});
  return d;
}
// Process CPU seconds over all threads (PoCL's and OpenMP's included): on a shared machine the wall
// clock depends on other load, CPU time much less.
double cpu_s() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }
double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// A STREAM triad (a = b + s * c), built here from source: a bench-only kernel stays out of the library.
cl_kernel triad_kernel() {
  static const char* src =
      "__kernel void triad(__global float* a, __global const float* b, __global const float* c, const float s,\n"
      "                    const int n) {\n"
      "  const int i = get_global_id(0);\n"
      "  if (i < n) a[i] = b[i] + s * c[i];\n"
      "}\n";
  static cl_kernel k = [] {
    cl_int err = CL_SUCCESS;
    cl_device_id dev = rt().device();
    cl_program p = clCreateProgramWithSource(rt().context(), 1, &src, nullptr, &err);
    if (err == CL_SUCCESS) err = clBuildProgram(p, 1, &dev, "", nullptr, nullptr);
    cl_kernel kk = err == CL_SUCCESS ? clCreateKernel(p, "triad", &err) : nullptr;
    if (err != CL_SUCCESS) throw std::runtime_error("bench_field: the triad kernel does not build");
    return kk;  // program and kernel live as long as the process
  }();
  return k;
}

// Device STREAM triad over 3 x 64 MiB, median of 5 (GB/s counting 12 bytes per element).
double triad_gbs() {
  static const double gbs = [] {
    const int n = 16 << 20;
    Buffer a(rt(), n * 4ull), b(rt(), n * 4ull), c(rt(), n * 4ull);
    b.fill(rt(), 1.f);
    c.fill(rt(), 2.f);
    cl_kernel k = triad_kernel();
    set_args(k, a, b, c, 3.f, n);
    launch1d(rt(), k, n, 256);
    rt().finish();
    std::vector<double> t;
    for (int i = 0; i < 5; ++i) {
      const double t0 = now_s();
      launch1d(rt(), k, n, 256);
      rt().finish();
      t.push_back(now_s() - t0);
    }
    std::sort(t.begin(), t.end());
    return 12.0 * n / t[2] / 1e9;
  }();
  return gbs;
}

void BM_Diffusion(benchmark::State& s) {
  const double c0 = cpu_s();
  for (auto _ : s) benchmark::DoNotOptimize(diffuse_weights(body_model(), GridSpec{}, ClosestSearch::kBvh, 2));
  s.counters["cpu_s"] = (cpu_s() - c0) / s.iterations();
  s.counters["voxels"] = static_cast<double>(GridSpec{}.voxels());
  s.counters["faces"] = body_model().num_faces();
}

// BVH against brute force on a coarse grid (brute force on the full grid would take minutes).
void BM_DiffusionCoarse(benchmark::State& s) {
  GridSpec g;
  g.n = {16, 16, 8};
  const ClosestSearch how = s.range(0) ? ClosestSearch::kBruteForce : ClosestSearch::kBvh;
  for (auto _ : s) benchmark::DoNotOptimize(diffuse_weights(body_model(), g, how, 2));
  s.SetLabel(s.range(0) ? "brute force" : "bvh");
}

void BM_Smoothing(benchmark::State& s) {
  const DiffusedField& nn = diffused();
  SmootherReport rep;
  const double c0 = cpu_s();
  for (auto _ : s) benchmark::DoNotOptimize(smooth_field(rt(), nn, SmootherConfig{}, &rep));
  s.counters["cpu_s"] = (cpu_s() - c0) / s.iterations();
  s.counters["fine_passes"] = rep.levels.back().passes;
  int coarse = 0;
  for (size_t l = 0; l + 1 < rep.levels.size(); ++l) coarse += rep.levels[l].passes;
  s.counters["coarse_passes"] = coarse;
  s.counters["energy_before"] = rep.energy_before;
  s.counters["energy_after"] = rep.energy_after;
  s.counters["fine_level_s"] = rep.levels.back().seconds;
}

void BM_BuildField(benchmark::State& s) {
  FieldConfig cfg;
  cfg.cache_dir = "off";
  FieldBuildReport rep;
  const double c0 = cpu_s();
  for (auto _ : s) benchmark::DoNotOptimize(LbsField::build(rt(), body_model(), cfg, &rep));
  s.counters["cpu_s"] = (cpu_s() - c0) / s.iterations();
  s.counters["diffusion_s"] = rep.diffusion_seconds;
  s.counters["smoothing_s"] = rep.smoothing_seconds;
}

// One relaxation pass (3 kernels: in-plane box sums, z sums + update, halo refresh) on the full field.
void BM_RelaxPass(benchmark::State& s) {
  const DiffusedField& nn = diffused();
  const int J = nn.num_joints;
  DeviceRelaxer dev(rt(), J);
  std::vector<float> keep(nn.grid.voxels(), 0.9f), anchor(nn.weights.size());
  for (size_t i = 0; i < anchor.size(); ++i) anchor[i] = 0.1f * nn.weights[i];
  dev.begin(nn.grid, anchor, keep, nn.weights);
  dev.relax_async();
  rt().finish();
  const double c0 = cpu_s();
  for (auto _ : s) {
    dev.relax_async();
    rt().finish();
  }
  s.counters["cpu_ms"] = (cpu_s() - c0) / s.iterations() * 1e3;
  const double field_bytes = static_cast<double>(nn.weights.size()) * 4.0;
  const double ideal = static_cast<double>(dev.bytes_per_pass());  // read W, anchor, keep; write W'
  const double ours = 6.0 * field_bytes;  // + write/read the in-plane sums T, re-read W in the z kernel
  s.counters["ideal_MB"] = ideal / 1e6;
  s.counters["moved_MB"] = ours / 1e6;
  s.counters["triad_GBs"] = triad_gbs();
  s.counters["ideal_GBs"] = benchmark::Counter(ideal, benchmark::Counter::kIsIterationInvariantRate);
  s.counters["moved_GBs"] = benchmark::Counter(ours, benchmark::Counter::kIsIterationInvariantRate);
  s.counters["bound_ms"] = ideal / (triad_gbs() * 1e9) * 1e3;  // a fused pass at triad bandwidth
}

void BM_Triad(benchmark::State& s) {
  for (auto _ : s) benchmark::DoNotOptimize(triad_gbs());
  s.counters["triad_GBs"] = triad_gbs();
}

}  // namespace

BENCHMARK(BM_Triad)->Iterations(1)->UseRealTime();
BENCHMARK(BM_RelaxPass)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
BENCHMARK(BM_DiffusionCoarse)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Diffusion)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_Smoothing)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
BENCHMARK(BM_BuildField)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_MAIN();
