// bench_mesh.cpp: screened Poisson reconstruction (mesh::poisson_reconstruct) on a person-sized cloud:
// the PLY in SKIRT_BENCH_MESH_PLY (points with normals; bench/bench_mesh_vs_open3d.py passes a built-in
// long-dress scan frame and a sparser subset of it), else one long-dress scan synthesised here. One
// benchmark per grid cell (SKIRT_BENCH_MESH_CELLS, metres, comma-separated; default 0.004,0.005),
// timed manually around the whole call (input checks to marching cubes) after an untimed warm-up on a
// small part of the cloud (which builds the kernels); counters give the mesh size,
// the solve/extract split, the V-cycles and passes on the fine level and the time of each phase (from
// one more, untimed call with PoissonConfig::profile, which waits for the device after every step). With
// SKIRT_BENCH_MESH_OUT set, the mesh of that call is written there as mesh_<cell in mm>mm.ply for the
// distance measurements. SKIRT_BENCH_MESH_RTOL, SKIRT_BENCH_MESH_SMOOTH, SKIRT_BENCH_MESH_CYCLES,
// SKIRT_BENCH_MESH_LEVELS and SKIRT_BENCH_MESH_SCREENING override residual_tolerance, smooth_passes,
// max_cycles, levels and screening (to study them).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "body/procedural_body.hpp"
#include "io/ply.hpp"
#include "mesh/mesh_file.hpp"
#include "mesh/poisson.hpp"
#include "synth/sequence.hpp"

namespace {

using namespace skirt;

const io::PlyData& cloud() {
  static const io::PlyData d = [] {
    if (const char* path = std::getenv("SKIRT_BENCH_MESH_PLY")) return io::read_ply(path);
    const body::BodyModel model = body::make_procedural_body();
    synth::SynthOptions o;
    o.outfit = synth::OutfitKind::kLongDress;
    o.frames = 1;
    io::PlyData out;
    synth::SequenceSynth s(model, o);
    s.run(synth::Split::kTrain, [&](const synth::FrameState& st) {
      out.positions = st.scan.points;
      out.normals = st.scan.normals;
    });
    return out;
  }();
  return d;
}

void BM_poisson(benchmark::State& state, float cell) {
  const io::PlyData& d = cloud();
  mesh::PoissonConfig cfg;
  cfg.cell = cell;
  if (const char* e = std::getenv("SKIRT_BENCH_MESH_RTOL")) cfg.residual_tolerance = std::stof(e);
  if (const char* e = std::getenv("SKIRT_BENCH_MESH_SMOOTH")) cfg.smooth_passes = std::atoi(e);
  if (const char* e = std::getenv("SKIRT_BENCH_MESH_CYCLES")) cfg.max_cycles = std::atoi(e);
  if (const char* e = std::getenv("SKIRT_BENCH_MESH_LEVELS")) cfg.levels = std::atoi(e);
  if (const char* e = std::getenv("SKIRT_BENCH_MESH_SCREENING")) cfg.screening = std::stof(e);
  mesh::PoissonReport rep;
  body::TriMesh m;
  {  // untimed warm-up on a small part of the cloud: the kernels are built (or loaded) on first use
    mesh::PoissonConfig w = cfg;
    w.cell = 0.f;
    w.resolution = 32;
    const size_t n = std::min<size_t>(d.num_points(), 2000);
    mesh::poisson_reconstruct(bench::rt(), d.positions.data(), d.normals.data(), n, w);
  }
  for (auto _ : state) {
    const auto t0 = bench::Clock::now();
    m = mesh::poisson_reconstruct(bench::rt(), d.positions.data(), d.normals.data(), d.num_points(), cfg, &rep);
    state.SetIterationTime(bench::seconds_since(t0));
  }
  cfg.profile = true;  // one more call, outside the timing, for the phase split
  m = mesh::poisson_reconstruct(bench::rt(), d.positions.data(), d.normals.data(), d.num_points(), cfg, &rep);
  state.counters["points"] = static_cast<double>(d.num_points());
  state.counters["vertices"] = m.num_vertices();
  state.counters["faces"] = m.num_faces();
  state.counters["solve_s"] = rep.seconds_solve;
  state.counters["extract_s"] = rep.seconds_extract;
  state.counters["fine_passes"] = rep.levels.back().passes;
  int passes = 0;
  for (const auto& l : rep.levels) passes += l.passes;
  state.counters["all_passes"] = passes;
  state.counters["fine_s"] = rep.levels.back().seconds;
  state.counters["fine_cycles"] = rep.levels.back().cycles;
  state.counters["fine_residual"] = rep.levels.back().residual;
  state.counters["levels"] = static_cast<double>(rep.levels.size());
  state.counters["sort_s"] = rep.seconds_sort;
  state.counters["inputs_s"] = rep.seconds_inputs;
  state.counters["relax_s"] = rep.seconds_relax;
  state.counters["transfer_s"] = rep.seconds_transfer;
  state.counters["read_s"] = rep.seconds_read;
  state.counters["marching_s"] = rep.seconds_marching;
  for (const auto& l : rep.levels)
    std::fprintf(stderr, "level %dx%dx%d: %d cycles, %d passes, residual %.2e, %.3f s\n", l.grid.n[0], l.grid.n[1],
                 l.grid.n[2], l.cycles, l.passes, l.residual, l.seconds);
  const auto& g = rep.levels.back().grid;
  state.counters["fine_voxels"] = static_cast<double>(g.voxels());
  if (const char* out = std::getenv("SKIRT_BENCH_MESH_OUT")) {
    char name[64];
    std::snprintf(name, sizeof name, "/mesh_%gmm.ply", cell * 1000.f);
    mesh::write_mesh(out + std::string(name), m);
  }
}

int register_all() {
  const char* e = std::getenv("SKIRT_BENCH_MESH_CELLS");
  std::stringstream ss(e ? e : "0.004,0.005");
  std::string item;
  while (std::getline(ss, item, ',')) {
    const float cell = std::stof(item);
    benchmark::RegisterBenchmark(("BM_poisson/cell_mm:" + std::to_string(cell * 1000.f).substr(0, 4)).c_str(),
                                 [cell](benchmark::State& s) { BM_poisson(s, cell); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->MinTime(0.5);
  }
  return 0;
}
const int registered = register_all();

}  // namespace
BENCHMARK_MAIN();
