// bench_geometry.cpp: nearest neighbours for a training batch, 4 frames x 47,911 predictions against
// 4 x 40,000 scan points, both directions: the device uniform grid (build + query), device brute
// force, and the baseline FLANN exact kd-tree (KDTreeSingleIndex) on 2 threads, all in the same run.
// Also the stack.md reference shape (50k random points queried by 50k) and a sweep of grid density.
// Data: procedural body-like surfaces (ellipsoids), predictions in parametric (UV-like) order,
// scan points in random order. Run with --benchmark_format=json --benchmark_repetitions=5.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "geometry/losses.hpp"
#include "geometry/matching.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/nn_reference.hpp"
#include "geometry/point_batch.hpp"
#include "runtime/runtime.hpp"

namespace {

using skirt::Buffer;
using skirt::Runtime;
using namespace skirt::geometry;

constexpr int kFrames = 4;
constexpr int kPred = 47911;
constexpr int kScan = 40000;

Runtime& runtime() {
  static std::unique_ptr<Runtime> rt = Runtime::create(skirt::DeviceSelector{});
  return *rt;
}

struct Part {
  float cx, cy, cz, rx, ry, rz;
};
// A standing figure about 1.7 m tall: torso, head, arms, legs.
const Part kParts[] = {{0.f, 0.1f, 0.f, 0.17f, 0.3f, 0.11f},      {0.f, 0.58f, 0.f, 0.1f, 0.12f, 0.11f},
                       {0.3f, 0.15f, 0.f, 0.05f, 0.3f, 0.05f},    {-0.3f, 0.15f, 0.f, 0.05f, 0.3f, 0.05f},
                       {0.1f, -0.62f, 0.f, 0.075f, 0.42f, 0.08f}, {-0.1f, -0.62f, 0.f, 0.075f, 0.42f, 0.08f}};

double part_area(const Part& p) {
  const double a = std::pow(p.rx, 1.6), b = std::pow(p.ry, 1.6), c = std::pow(p.rz, 1.6);
  return 4 * M_PI * std::pow((a * b + a * c + b * c) / 3, 1 / 1.6);
}

// n points on frame f's figure (arms swing with f). Parametric order (part, latitude, longitude) when
// ordered, else uniform random directions in random order. noise: Gaussian jitter in metres.
std::vector<float> figure(int n, int f, bool ordered, float noise, uint32_t seed) {
  std::mt19937 g(seed);
  std::normal_distribution<float> nd(0.f, 1.f);
  double total = 0;
  for (const Part& p : kParts) total += part_area(p);
  std::vector<float> out;
  out.reserve(3 * n);
  int left = n;
  const int parts = sizeof(kParts) / sizeof(kParts[0]);
  for (int k = 0; k < parts; ++k) {
    Part p = kParts[k];
    if (k == 2 || k == 3) p.cz += 0.05f * f * (k == 2 ? 1 : -1);
    const int m = k == parts - 1 ? left : static_cast<int>(n * part_area(p) / total);
    left -= m;
    const int rows = std::max(1, static_cast<int>(std::sqrt(m / 2.0)));
    for (int j = 0; j < m; ++j) {
      float x, y, z;
      if (ordered) {
        const int r = j % rows, c = j / rows;  // latitude fastest: a UV raster
        const float th = static_cast<float>(M_PI) * (r + 0.5f) / rows;
        const float ph = 2.f * static_cast<float>(M_PI) * (c + 0.5f) / std::max(1, (m + rows - 1) / rows);
        x = std::sin(th) * std::cos(ph);
        y = std::cos(th);
        z = std::sin(th) * std::sin(ph);
      } else {
        x = nd(g);
        y = nd(g);
        z = nd(g);
        const float l = std::sqrt(x * x + y * y + z * z) + 1e-12f;
        x /= l;
        y /= l;
        z /= l;
      }
      out.push_back(p.cx + p.rx * x + noise * nd(g));
      out.push_back(p.cy + p.ry * y + noise * nd(g));
      out.push_back(p.cz + p.rz * z + noise * nd(g));
    }
  }
  if (!ordered) {  // scan samples come in random order
    std::vector<int> perm(n);
    for (int i = 0; i < n; ++i) perm[i] = i;
    std::shuffle(perm.begin(), perm.end(), g);
    std::vector<float> shuffled(3 * n);
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) shuffled[3 * i + c] = out[3 * perm[i] + c];
    out.swap(shuffled);
  }
  return out;
}

struct Data {
  std::vector<std::vector<float>> pred, scan;
  PointBatch pred_dev, scan_dev;
};

const Data& data() {
  static std::unique_ptr<Data> d = [] {
    auto p = std::make_unique<Data>();
    for (int f = 0; f < kFrames; ++f) {
      p->pred.push_back(figure(kPred, f, true, 0.004f, 100 + f));
      p->scan.push_back(figure(kScan, f, false, 0.f, 200 + f));
    }
    p->pred_dev = PointBatch::upload(runtime(), p->pred);
    p->scan_dev = PointBatch::upload(runtime(), p->scan);
    return p;
  }();
  return *d;
}

// Process CPU seconds (all threads, PoCL's workers included): less sensitive than wall time to other
// sessions sharing the 2 cores.
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

struct CpuClock {
  double start = process_cpu_s();
  void report(benchmark::State& state) const {
    state.counters["cpu_ms"] = 1e3 * (process_cpu_s() - start) / static_cast<double>(state.iterations());
  }
};

void set_counters(benchmark::State& state, double queries) {
  state.counters["queries_per_s"] = benchmark::Counter(queries, benchmark::Counter::kIsIterationInvariantRate);
}

// Device grid, both directions: build both grids and query both ways (what a training step does).
void BM_GridBothDirections(benchmark::State& state) {
  Runtime& rt = runtime();
  const Data& d = data();
  const GridOptions opt{static_cast<float>(state.range(0)) / 4.f};
  PointGrid gp, gs;
  Buffer i1, d1, i2, d2;
  const CpuClock cpu;
  for (auto _ : state) {
    gp.build(rt, d.pred_dev, opt);
    gs.build(rt, d.scan_dev, opt);
    gp.nearest(rt, d.scan_dev, i1, d1);
    gs.nearest(rt, d.pred_dev, i2, d2);
    rt.finish();
  }
  cpu.report(state);
  state.counters["cells_per_point"] = opt.cells_per_point;
  set_counters(state, kFrames * (kPred + kScan));
}
// Device grids over both sets: with `build` they are rebuilt in the timed loop (else once before it);
// with `query` the loop runs the nearest-neighbour queries both ways, visited in their own grid's cell
// order (PointGrid::nearest(grid)).
void grid_both(benchmark::State& state, bool build, bool query) {
  Runtime& rt = runtime();
  const Data& d = data();
  const GridOptions opt{static_cast<float>(state.range(0)) / 4.f};
  PointGrid gp, gs;
  Buffer i1, d1, i2, d2;
  auto build_both = [&] {
    gp.build(rt, d.pred_dev, opt);
    gs.build(rt, d.scan_dev, opt);
  };
  if (!build) build_both();
  rt.finish();
  const CpuClock cpu;
  for (auto _ : state) {
    if (build) build_both();
    if (query) {
      gp.nearest(rt, gs, i1, d1);
      gs.nearest(rt, gp, i2, d2);
    }
    rt.finish();
  }
  cpu.report(state);
  state.counters["cells_per_point"] = opt.cells_per_point;
  if (query) set_counters(state, kFrames * (kPred + kScan));
}

void BM_GridBothDirectionsSorted(benchmark::State& state) { grid_both(state, true, true); }
BENCHMARK(BM_GridBothDirectionsSorted)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(6)
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

BENCHMARK(BM_GridBothDirections)->Arg(2)->Arg(4)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Device grids, build only (both sets).
void BM_GridBuildBoth(benchmark::State& state) { grid_both(state, true, false); }
BENCHMARK(BM_GridBuildBoth)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(12)
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Device grids, queries only (both directions, grids prebuilt, cell order).
void BM_GridQueryBothSorted(benchmark::State& state) { grid_both(state, false, true); }
BENCHMARK(BM_GridQueryBothSorted)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(12)
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Device brute force (SoA float16), both directions.
void BM_BruteBothDirections(benchmark::State& state) {
  Runtime& rt = runtime();
  const Data& d = data();
  Buffer i1, d1, i2, d2;
  const CpuClock cpu;
  for (auto _ : state) {
    nearest_brute(rt, d.scan_dev, d.pred_dev, i1, d1);
    nearest_brute(rt, d.pred_dev, d.scan_dev, i2, d2);
    rt.finish();
  }
  cpu.report(state);
  set_counters(state, kFrames * (kPred + kScan));
}
BENCHMARK(BM_BruteBothDirections)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Baseline: FLANN KDTreeSingleIndex (leaf 10), build both trees per frame and query both ways, 2 threads.
void BM_FlannBothDirections(benchmark::State& state) {
  const Data& d = data();
  std::vector<int> idx;
  std::vector<float> d2;
  const CpuClock cpu;
  for (auto _ : state) {
    for (int f = 0; f < kFrames; ++f) {
      FlannIndex tp(d.pred[f]), ts(d.scan[f]);
      tp.knn(d.scan[f], 1, idx, d2, 2);
      ts.knn(d.pred[f], 1, idx, d2, 2);
    }
  }
  cpu.report(state);
  set_counters(state, kFrames * (kPred + kScan));
}
BENCHMARK(BM_FlannBothDirections)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

// kNN radii for the adaptive weights: grid over the predictions, K = 5 including self, all 4 frames.
void BM_KnnRadiusGrid(benchmark::State& state) {
  Runtime& rt = runtime();
  const Data& d = data();
  const GridOptions opt{static_cast<float>(state.range(0)) / 4.f};
  PointGrid g;
  Buffer radius;
  const CpuClock cpu;
  for (auto _ : state) {
    g.build(rt, d.pred_dev, opt);
    g.knn_radius_self(rt, radius, 5);
    rt.finish();
  }
  cpu.report(state);
  set_counters(state, kFrames * kPred);
}
BENCHMARK(BM_KnnRadiusGrid)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(12)
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_KnnRadiusFlann(benchmark::State& state) {
  const Data& d = data();
  std::vector<int> idx;
  std::vector<float> d2;
  const CpuClock cpu;
  for (auto _ : state)
    for (int f = 0; f < kFrames; ++f) {
      FlannIndex t(d.pred[f]);
      t.knn(d.pred[f], 5, idx, d2, 2);
    }
  cpu.report(state);
  set_counters(state, kFrames * kPred);
}
BENCHMARK(BM_KnnRadiusFlann)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The Chamfer loss terms of a training step given the matching: s2m, m2s and normal L1 with gradients,
// two-pass reductions, one read of the scalars.
void BM_ChamferLossesWithGrad(benchmark::State& state) {
  Runtime& rt = runtime();
  const Data& d = data();
  ChamferMatch m;
  m.update(rt, d.pred_dev, d.scan_dev);
  LossWorkspace ws(rt, 4);
  Buffer gp(rt, d.pred_dev.field_floats(3) * sizeof(float)), gn(rt, d.pred_dev.field_floats(3) * sizeof(float));
  const Buffer& normals = d.pred_dev.xyz;  // any 3-channel field serves as normals for timing
  Buffer scan_normals(rt, d.scan_dev.field_floats(3) * sizeof(float));
  scan_normals.fill(rt, 0.5f);
  rt.finish();  // the matching is enqueued work: keep it out of the timing
  const CpuClock cpu;
  for (auto _ : state) {
    gp.fill(rt, 0.f);
    gn.fill(rt, 0.f);
    loss_s2m(rt, ws, TermOut{0}, d.scan_dev, d.pred_dev, m.scan_to_pred, nullptr, Grad{&gp, 1e4f});
    loss_m2s_plane(rt, ws, TermOut{1}, d.pred_dev, d.scan_dev, scan_normals, m.pred_to_scan, nullptr, Grad{&gp, 1e4f});
    loss_normal_l1(rt, ws, TermOut{2}, d.pred_dev, normals, d.scan_dev, scan_normals, m.pred_to_scan, nullptr,
                   Grad{&gn, 1.f});
    benchmark::DoNotOptimize(ws.read(rt));
  }
  cpu.report(state);
}
BENCHMARK(BM_ChamferLossesWithGrad)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

// stack.md shape: 50,000 uniform random points queried by 50,000 (one frame, one direction).
const std::vector<float>& cube(int which) {
  static std::vector<std::vector<float>> c = [] {
    std::vector<std::vector<float>> v(2);
    std::mt19937 g(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    for (auto& s : v)
      for (int i = 0; i < 3 * 50000; ++i) s.push_back(u(g));
    return v;
  }();
  return c[which];
}

void BM_Cube50kGridBuildQuery(benchmark::State& state) {
  Runtime& rt = runtime();
  const PointBatch t = PointBatch::upload(rt, {cube(0)}), q = PointBatch::upload(rt, {cube(1)});
  const GridOptions opt{static_cast<float>(state.range(0)) / 4.f};
  PointGrid g;
  Buffer idx, d2;
  const CpuClock cpu;
  for (auto _ : state) {
    g.build(rt, t, opt);
    g.nearest(rt, q, idx, d2);
    rt.finish();
  }
  cpu.report(state);
  set_counters(state, 50000);
}
BENCHMARK(BM_Cube50kGridBuildQuery)
    ->Arg(1)
    ->Arg(2)
    ->Arg(6)
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_Cube50kFlannQuery(benchmark::State& state) {
  FlannIndex index(cube(0));
  std::vector<int> idx;
  std::vector<float> d2;
  const CpuClock cpu;
  for (auto _ : state) index.knn(cube(1), 1, idx, d2, 2);
  cpu.report(state);
  set_counters(state, 50000);
}
BENCHMARK(BM_Cube50kFlannQuery)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Cube50kFlannBuildQuery(benchmark::State& state) {
  std::vector<int> idx;
  std::vector<float> d2;
  const CpuClock cpu;
  for (auto _ : state) {
    FlannIndex index(cube(0));
    index.knn(cube(1), 1, idx, d2, 2);
  }
  cpu.report(state);
  set_counters(state, 50000);
}
BENCHMARK(BM_Cube50kFlannBuildQuery)->MinWarmUpTime(0.2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
