// bench_render.cpp: the software point renderer on one predicted frame's worth of points (47,911, the
// SkiRT/POP query count) at 512x512, in ms per frame: normal colour and Lambert, with the spacing
// estimate included (a plain call) or given (a turntable), without hole filling, and the spacing
// estimate alone. The single-thread normal-colour render is the baseline for the thread ratio.
// Data: a procedural standing figure (ellipsoids, points spread by area, analytic normals) framed
// from the front at yaw 20. Run with --benchmark_format=json --benchmark_repetitions=5.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "render/camera.hpp"
#include "render/point_renderer.hpp"
#include "render/point_spacing.hpp"

namespace {

using namespace skirt::render;

constexpr int kPoints = 47911;
constexpr int kSize = 512;

struct Figure {
  std::vector<float> xyz, normals;
  Camera camera;
};

// Torso, head, arms and legs of a figure about 1.7 m tall, sampled uniformly by (approximate) area.
const Figure& figure() {
  static const Figure f = [] {
    struct Part {
      float c[3], r[3];
    };
    const Part parts[] = {
        {{0.f, 0.1f, 0.f}, {0.17f, 0.3f, 0.11f}},      {{0.f, 0.58f, 0.f}, {0.1f, 0.12f, 0.11f}},
        {{0.3f, 0.15f, 0.f}, {0.05f, 0.3f, 0.05f}},    {{-0.3f, 0.15f, 0.f}, {0.05f, 0.3f, 0.05f}},
        {{0.1f, -0.62f, 0.f}, {0.075f, 0.42f, 0.08f}}, {{-0.1f, -0.62f, 0.f}, {0.075f, 0.42f, 0.08f}}};
    std::vector<double> area;
    for (const Part& p : parts) {  // Knud Thomsen's ellipsoid area approximation
      const double a = std::pow(p.r[0], 1.6), b = std::pow(p.r[1], 1.6), c = std::pow(p.r[2], 1.6);
      area.push_back(std::pow((a * b + a * c + b * c) / 3, 1 / 1.6));
    }
    std::mt19937 g(5);
    std::discrete_distribution<int> pick(area.begin(), area.end());
    std::normal_distribution<float> nd;
    Figure fig;
    for (int i = 0; i < kPoints; ++i) {
      const Part& p = parts[pick(g)];
      float d[3] = {nd(g), nd(g), nd(g)};
      const float l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + 1e-12f;
      float n[3], nl = 0.f;
      for (int k = 0; k < 3; ++k) {
        d[k] /= l;
        fig.xyz.push_back(p.c[k] + p.r[k] * d[k]);
        n[k] = d[k] / p.r[k];
        nl += n[k] * n[k];
      }
      for (int k = 0; k < 3; ++k) fig.normals.push_back(n[k] / std::sqrt(nl));
    }
    fig.camera = frame_points(fig.xyz, 20.f, kSize, kSize);
    return fig;
  }();
  return f;
}

void set_threads(int t) {
#ifdef _OPENMP
  omp_set_num_threads(t);
#else
  (void)t;
#endif
}

void render(benchmark::State& state, RenderOptions o, bool given_spacing) {
  const Figure& f = figure();
  set_threads(static_cast<int>(state.range(0)));
  if (given_spacing) o.point_spacing = estimate_point_spacing(f.xyz.data(), kPoints);
  for (auto _ : state) {
    Image im = render_points(f.xyz.data(), f.normals.data(), kPoints, f.camera, o);
    benchmark::DoNotOptimize(im.rgba.data());
  }
  state.counters["points"] = kPoints;
}

void BM_RenderNormalColour(benchmark::State& state) { render(state, {}, false); }

void BM_RenderLambert(benchmark::State& state) {
  RenderOptions o;
  o.shading = RenderOptions::kLambert;
  render(state, o, false);
}

void BM_RenderGivenSpacing(benchmark::State& state) { render(state, {}, true); }

void BM_RenderNoHoleFill(benchmark::State& state) {
  RenderOptions o;
  o.fill_holes = false;
  render(state, o, true);
}

void BM_EstimateSpacing(benchmark::State& state) {
  const Figure& f = figure();
  set_threads(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(estimate_point_spacing(f.xyz.data(), kPoints));
}

BENCHMARK(BM_RenderNormalColour)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderLambert)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderGivenSpacing)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderNoHoleFill)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EstimateSpacing)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
