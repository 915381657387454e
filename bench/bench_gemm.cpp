// bench_gemm.cpp: GEMM at the method's layer shapes, in one run: our CPU kernel (gemm_cpu.cl, forced
// on), CLBlast with its own built-in parameters and with skirt's tuned entry (all through skirt::gemm,
// so the skinny kernels count too; the CLBlast runs have the CPU kernel off), OpenBLAS on 1 and 2
// threads, and Eigen on 1 and 2 threads. Counter GFLOP/s; JSON with --benchmark_format=json; compare
// medians with --benchmark_repetitions=5 (add --benchmark_enable_random_interleaving=true on a shared
// machine). Every shape is column-major C = A * B^T, the point-MLP forward; shape 13 (m = 256, k =
// 191,744) is the weight-gradient form dW = dY^T X with point-major operands. Counter GFLOP/cpu-s
// divides by the whole process's CPU time (driver threads included) and busy_cores is that CPU time
// over the wall time: where other jobs keep the cores busy, the rate per CPU-second compares paths
// that got different shares of them (driver threads that spin while waiting count against it).
//
// The skinny shapes (n = 3 and 22 outputs, shapes 4 and 5) are bound by reading A once, not by FLOPs:
// counter GB/s is every GEMM's operand traffic 4 (mk + kn + mn) bytes per second, and two yardsticks read
// the same A: BM_StreamProbe, skirt's sum-of-slices kernel over it (k slices of m floats: the layout of
// column-major A; reads mk floats and writes m, nothing else), and BM_HostRead, 1 or 2 host threads
// summing the same floats. Skinny GB/s over theirs is the fraction of the memory-bandwidth bound reached.
//
// OpenBLAS reads OPENBLAS_CORETYPE / OPENBLAS_L2_SIZE when it loads; this machine sets them to values
// that halve its speed (stack.md pitfall 6), so main() re-executes the binary with both unset.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <memory>
#include <random>
#include <thread>
#include <vector>

#ifdef SKIRT_HAVE_OPENBLAS
#include <cblas.h>
extern "C" void openblas_set_num_threads(int);
#endif

#include "runtime/buffer.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"
#include "runtime/tuning.hpp"

using namespace skirt;

namespace {

struct Shape {
  int64_t m, k, n;
};
// 50,000 points padded to 128, and the layer widths of the decoders (input -> output channels).
// Then the CPU-kernel comparison set (bench/NOTES-gemm.md): 133 inputs padded to 144, a wide layer,
// convolutions as im2col (4096 x 512 -> 64, 65536 x 576 -> 32), a weight gradient over 191,744 points,
// and small products where launch overhead dominates (a deep 3x3 conv level, small layers).
const Shape kShapes[] = {
    {50048, 256, 256}, {50048, 133, 256},     {50048, 389, 256}, {50048, 90, 256},  {50048, 256, 3},   {50048, 256, 22},
    {50000, 256, 256}, {4 * 47911, 256, 256}, {50048, 64, 256},  {50048, 144, 256}, {16384, 512, 512}, {4096, 512, 64},
    {65536, 576, 32},  {256, 191744, 256},    {256, 1152, 128},  {1024, 64, 64},    {128, 32, 32},     {65536, 72, 16},
    {65536, 16, 72},   {16384, 144, 4},       {16384, 4, 144},   {4096, 288, 8},    {4096, 8, 288}};

Runtime& rt() {
  static std::unique_ptr<Runtime> r = [] {
    RuntimeOptions o;
    o.apply_tuning = false;  // captured below: CLBlast's defaults first, then ours on demand
    return Runtime::create(DeviceSelector{}, o);
  }();
  return *r;
}

// CLBlast's own parameters, read before anything overrides them.
const TuningEntry& clblast_defaults() {
  static TuningEntry e = [] {
    TuningEntry t{"clblast-defaults", "CLBlast", {}};
    for (const char* k : {"Xgemm", "GemmRoutine"}) t.kernels[k] = current_clblast_params(rt().info(), k);
    return t;
  }();
  return e;
}

std::vector<float> rnd(size_t n, uint32_t seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<float> d(-1, 1);
  std::vector<float> v(n);
  for (auto& x : v) x = d(g);
  return v;
}

double process_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return double(t.tv_sec) + 1e-9 * double(t.tv_nsec);
}

// Process CPU time and wall time over a benchmark's timed loop (all repetitions' iterations).
struct CpuClock {
  double cpu0 = process_cpu_s();
  std::chrono::steady_clock::time_point wall0 = std::chrono::steady_clock::now();
};

void set_flops(benchmark::State& st, const Shape& s, const CpuClock& clock) {
  const double gflop = 2.0 * s.m * s.n * s.k * 1e-9;
  const double cpu = process_cpu_s() - clock.cpu0;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock.wall0).count();
  st.counters["GFLOP/s"] = benchmark::Counter(gflop, benchmark::Counter::kIsIterationInvariantRate);
  st.counters["GFLOP/cpu-s"] = cpu > 0 ? gflop * double(st.iterations()) / cpu : 0.0;
  st.counters["busy_cores"] = wall > 0 ? cpu / wall : 0.0;
  st.counters["GB/s"] = benchmark::Counter(4e-9 * double(s.m * s.k + s.k * s.n + s.m * s.n),
                                           benchmark::Counter::kIsIterationInvariantRate);
  st.counters["M"] = s.m, st.counters["K"] = s.k, st.counters["N"] = s.n;
}

// Reading A of shape m x k once (the skinny shapes' bound); counter GB/s counts the bytes read and written.
void set_bandwidth(benchmark::State& st, const Shape& s, double bytes) {
  st.counters["GB/s"] = benchmark::Counter(bytes * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  st.counters["M"] = s.m, st.counters["K"] = s.k, st.counters["N"] = s.n;
}

void BM_StreamProbe(benchmark::State& st) {
  const Shape s = kShapes[st.range(0)];
  Buffer a = Buffer::from(rt(), rnd(s.m * s.k, 1)), out(rt(), s.m * 4);
  cl_kernel k = rt().kernel("util", "skirt_util_sum_slices");
  set_args(k, a, static_cast<cl_uint>(s.k), static_cast<cl_uint>(s.m), 1u, 1.f, 0.f, out, 0u, static_cast<cl_uint>(s.m),
           0);
  auto call = [&] {
    launch2d(rt(), k, s.m, 1, 64, 1);
    rt().finish();
  };
  call();
  for (auto _ : st) call();
  set_bandwidth(st, s, 4.0 * double(s.m * s.k + s.m));
}

void BM_HostRead(benchmark::State& st) {
  const Shape s = kShapes[st.range(0)];
  const int threads = static_cast<int>(st.range(1));
  const std::vector<float> a = rnd(s.m * s.k, 1);
  std::vector<double> part(threads);
  for (auto _ : st) {
    std::vector<std::thread> pool;
    const size_t n = a.size(), chunk = (n + threads - 1) / threads;
    for (int t = 0; t < threads; ++t)
      pool.emplace_back([&, t] {
        float acc[16] = {};
        const size_t lo = std::min(n, t * chunk), hi = std::min(n, lo + chunk);
        size_t i = lo;
        for (; i + 16 <= hi; i += 16)
          for (int l = 0; l < 16; ++l) acc[l] += a[i + l];
        for (; i < hi; ++i) acc[0] += a[i];
        double sum = 0;
        for (float v : acc) sum += v;
        part[t] = sum;
      });
    for (auto& th : pool) th.join();
    benchmark::DoNotOptimize(part.data());
  }
  set_bandwidth(st, s, 4.0 * double(s.m * s.k));
}

// skirt::gemm with the CPU kernel forced on (cpu = true) or off (CLBlast, defaults or tuned).
void run_gemm(benchmark::State& st, bool cpu, bool tuned) {
  const Shape s = kShapes[st.range(0)];
  gemm_set_cpu_kernel(cpu ? GemmCpuKernel::kAlways : GemmCpuKernel::kNever);
  Buffer x = Buffer::from(rt(), rnd(s.m * s.k, 1)), w = Buffer::from(rt(), rnd(s.k * s.n, 2)), y(rt(), s.m * s.n * 4);
  auto call = [&] {
    gemm(rt(), Trans::kNo, Trans::kYes, s.m, s.n, s.k, 1.f, x.mem(), 0, s.m, w.mem(), 0, s.n, 0.f, y.mem(), 0, s.m);
    rt().finish();
  };
  call();  // compile outside the timing
  const CpuClock clock;
  for (auto _ : st) call();
  set_flops(st, s, clock);
  const std::string path = gemm_path(rt(), Trans::kNo, Trans::kYes, s.m, s.n, s.k);
  st.SetLabel(path == "clblast" ? path + (tuned ? " tuned" : " clblast-defaults") : path);
  gemm_set_cpu_kernel(GemmCpuKernel::kAuto);
}

void BM_CLBlast(benchmark::State& st, bool tuned) {
  const TuningEntry& defaults = clblast_defaults();
  apply_tuning(rt().info(), tuned ? resolve_tuning(rt().cache_dir(), rt().info()) : defaults);
  run_gemm(st, false, tuned);
}

void BM_GemmCpu(benchmark::State& st) { run_gemm(st, true, false); }

#ifdef SKIRT_HAVE_OPENBLAS
void BM_OpenBLAS(benchmark::State& st) {
  const Shape s = kShapes[st.range(0)];
  openblas_set_num_threads(static_cast<int>(st.range(1)));
  auto x = rnd(s.m * s.k, 1), w = rnd(s.k * s.n, 2);
  std::vector<float> y(s.m * s.n);
  const CpuClock clock;
  for (auto _ : st) {
    cblas_sgemm(CblasColMajor, CblasNoTrans, CblasTrans, s.m, s.n, s.k, 1.f, x.data(), s.m, w.data(), s.n, 0.f,
                y.data(), s.m);
    benchmark::DoNotOptimize(y.data());
  }
  set_flops(st, s, clock);
}
#endif

void BM_Eigen(benchmark::State& st) {
  const Shape s = kShapes[st.range(0)];
  Eigen::setNbThreads(static_cast<int>(st.range(1)));
  auto xv = rnd(s.m * s.k, 1), wv = rnd(s.k * s.n, 2);
  Eigen::Map<Eigen::MatrixXf> X(xv.data(), s.m, s.k), W(wv.data(), s.n, s.k);
  Eigen::MatrixXf Y(s.m, s.n);
  const CpuClock clock;
  for (auto _ : st) {
    Y.noalias() = X * W.transpose();
    benchmark::DoNotOptimize(Y.data());
  }
  set_flops(st, s, clock);
}

void shapes(benchmark::internal::Benchmark* b) {
  for (int i = 0; i < int(std::size(kShapes)); ++i) b->Args({i});
}
void shapes_threads(benchmark::internal::Benchmark* b) {
  for (int i = 0; i < int(std::size(kShapes)); ++i)
    for (int t : {1, 2}) b->Args({i, t});
}

}  // namespace

BENCHMARK(BM_GemmCpu)->Apply(shapes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CLBlast, defaults, false)->Apply(shapes)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CLBlast, tuned, true)->Apply(shapes)->UseRealTime()->Unit(benchmark::kMillisecond);
#ifdef SKIRT_HAVE_OPENBLAS
BENCHMARK(BM_OpenBLAS)->Apply(shapes_threads)->UseRealTime()->Unit(benchmark::kMillisecond);
#endif
BENCHMARK(BM_Eigen)->Apply(shapes_threads)->UseRealTime()->Unit(benchmark::kMillisecond);
// The skinny shapes' memory-bandwidth yardsticks (shapes 4 and 5: 50,048 x 256 -> 3 and -> 22).
BENCHMARK(BM_StreamProbe)->Arg(4)->Arg(5)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HostRead)->Args({4, 1})->Args({4, 2})->UseRealTime()->Unit(benchmark::kMillisecond);

int main(int argc, char** argv) {
  if (std::getenv("OPENBLAS_CORETYPE") || std::getenv("OPENBLAS_L2_SIZE")) {
    unsetenv("OPENBLAS_CORETYPE");
    unsetenv("OPENBLAS_L2_SIZE");
    execv("/proc/self/exe", argv);  // reload OpenBLAS with its own CPU detection
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
