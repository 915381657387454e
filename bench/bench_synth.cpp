// bench_synth.cpp: the synthetic captures: a whole sequence per outfit (cloth simulation + 40,000-point
// scans), reported per frame, with the simulation alone as the baseline measured in the same run, plus
// the garments' vertex counts and the penetration of the last frame. Frames per sequence come from
// SKIRT_BENCH_SYNTH_FRAMES (default 60; the target is 200 in a minute or two on 2 cores).
// Run with --benchmark_format=json; each benchmark runs one sequence (Iterations(1)).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "body/procedural_body.hpp"
#include "synth/metrics.hpp"
#include "synth/sequence.hpp"

namespace {

using namespace skirt::synth;

const skirt::body::BodyModel& body() {
  static const skirt::body::BodyModel m = skirt::body::make_procedural_body();
  return m;
}

int frames() {
  const char* e = std::getenv("SKIRT_BENCH_SYNTH_FRAMES");
  return e ? std::max(1, std::atoi(e)) : 60;
}

void run_sequence(benchmark::State& state, OutfitKind outfit, bool scans, bool raw) {
  SynthOptions o;
  o.outfit = outfit;
  o.frames = frames();
  o.make_scans = scans;
  o.scan.raw = raw;
  o.normalize = false;
  double sim = 0, scan = 0;
  int n = 0;
  FrameState last;
  for (auto _ : state) {
    SequenceSynth s(body(), o);
    s.run(Split::kTrain, [&](const FrameState& st) {
      sim += st.seconds_sim;
      scan += st.seconds_scan;
      ++n;
      if (st.index + 1 == o.frames) last = st;
    });
    int cloth = 0;
    for (const Garment& g : s.outfit().garments) cloth += g.num_vertices();
    state.counters["cloth_vertices"] = cloth;
    float ok = 1.f, deepest = 1.f;
    for (size_t g = 0; g < last.garment_vertices.size(); ++g) {
      const PenetrationStats p = penetration(last.body_vertices, body().faces, last.garment_vertices[g]);
      ok = std::min(ok, p.fraction_ok);
      deepest = std::min(deepest, p.min_signed_distance);
    }
    state.counters["last_frame_ok_fraction"] = ok;
    state.counters["last_frame_min_sd_mm"] = deepest * 1000.f;
  }
  state.counters["frames"] = n;
  state.counters["sim_s_per_frame"] = sim / std::max(1, n);
  state.counters["scan_s_per_frame"] = scan / std::max(1, n);
  state.counters["scan_points"] = last.scan.points.size() / 3;
}

void BM_SimulateOnly(benchmark::State& s) { run_sequence(s, static_cast<OutfitKind>(s.range(0)), false, false); }
void BM_SimulateAndScan(benchmark::State& s) { run_sequence(s, static_cast<OutfitKind>(s.range(0)), true, false); }
void BM_SimulateAndRawScan(benchmark::State& s) { run_sequence(s, static_cast<OutfitKind>(s.range(0)), true, true); }

// 0 short skirt, 1 long skirt, 2 long dress, 3 T-shirt + trousers.
BENCHMARK(BM_SimulateOnly)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SimulateAndScan)->DenseRange(0, 3)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();
BENCHMARK(BM_SimulateAndRawScan)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
