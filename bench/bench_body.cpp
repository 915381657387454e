// bench_body.cpp: posing a batch of 4 frames and UV posmaps at 128²/256², device vs the CPU reference
// (lib/body/posing.hpp, lib/body/posmap.hpp). Body: the procedural body (~7k vertices, 24 joints) with
// synthetic SMPL-sized blend shapes added (10 shape, 207 pose directions) so the per-vertex blend-shape
// work is as in SMPL. Times are wall-clock per iteration including the queue finish (UseRealTime).
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>

#include "bench_support.hpp"
#include "body/posing.hpp"
#include "body/posmap.hpp"
#include "body/procedural_body.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"

namespace {

using namespace skirt;
using skirt::bench::rt;
using namespace skirt::body;

const BodyModel& model() {
  static BodyModel m = [] {
    BodyModel b = make_procedural_body();
    const size_t V = b.num_vertices;
    b.num_shape = 10;
    b.shapedirs.resize(V * 3 * 10);
    for (size_t i = 0; i < b.shapedirs.size(); ++i) b.shapedirs[i] = 1e-3f * std::sin(0.1f * i);
    b.num_pose_basis = 9 * (b.num_joints - 1);
    b.posedirs.resize(V * 3 * b.num_pose_basis);
    for (size_t i = 0; i < b.posedirs.size(); ++i) b.posedirs[i] = 1e-4f * std::cos(0.37f * i);
    return b;
  }();
  return m;
}

PoseBatch batch4() {
  PoseBatch b;
  b.frames = 4;
  const int J = model().num_joints;
  for (int i = 0; i < 4 * J * 3; ++i) b.poses.push_back(0.3f * std::sin(1.3f * i));
  b.trans = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0, 0, 0, 0.1f};
  b.betas = {0.5f, -0.2f};
  return b;
}

void BM_PoseCpu(benchmark::State& s) {
  const PoseBatch b = batch4();  // (batch4 builds the body first)
  for (auto _ : s) benchmark::DoNotOptimize(pose_cpu(model(), b));
  s.counters["vertices"] = model().num_vertices;
}

void BM_PoseDevice(benchmark::State& s) {
  BodyPoser poser(rt(), model());
  const PoseBatch b = batch4();
  Buffer v, n;
  poser.pose(b, v, n);  // compile + shape upload outside the timing
  rt().finish();
  for (auto _ : s) {
    poser.pose(b, v, n);
    rt().finish();
  }
}

void BM_RasterCpu(benchmark::State& s) {
  model();  // build the body outside the timing
  for (auto _ : s) benchmark::DoNotOptimize(rasterize_uv_cpu(model(), static_cast<int>(s.range(0))));
}

void BM_RasterDevice(benchmark::State& s) {
  rasterize_uv_device(rt(), model(), static_cast<int>(s.range(0)));
  for (auto _ : s) benchmark::DoNotOptimize(rasterize_uv_device(rt(), model(), static_cast<int>(s.range(0))));
}

// Posmaps of 4 already-posed frames.
void BM_PosmapCpu(benchmark::State& s) {
  const UvRaster r = rasterize_uv_cpu(model(), static_cast<int>(s.range(0)));
  const PosedMeshes p = pose_cpu(model(), batch4());
  const size_t V3 = static_cast<size_t>(model().num_vertices) * 3;
  for (auto _ : s)
    for (int f = 0; f < 4; ++f) benchmark::DoNotOptimize(posmap_cpu(model(), r, &p.vertices[f * V3]));
  s.counters["covered"] = r.covered();
}

void BM_PosmapDevice(benchmark::State& s) {
  const UvRaster r = rasterize_uv_cpu(model(), static_cast<int>(s.range(0)));
  BodyPoser poser(rt(), model());
  Buffer v, n, out;
  poser.pose(batch4(), v, n);
  BaryInterpolator interp = BaryInterpolator::for_posmap(rt(), model(), r);
  const size_t V3 = static_cast<size_t>(model().num_vertices) * 3;
  interp.interpolate(v, 3, 4, V3, out);
  rt().finish();
  for (auto _ : s) {
    interp.interpolate(v, 3, 4, V3, out);
    rt().finish();
  }
}

}  // namespace

BENCHMARK(BM_PoseCpu)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PoseDevice)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RasterCpu)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RasterDevice)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PosmapCpu)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PosmapDevice)->Arg(128)->Arg(256)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
