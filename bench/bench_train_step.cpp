// bench_train_step.cpp: one complete SkiRT training step on the default OpenCL device, as the trainer
// runs it (model::train_step): batch load, UNet over the posmaps, feature sampling, LBS network,
// shape decoder, composition, nearest neighbours both ways with the adaptive kNN weights, every
// loss, backward through all of it, latent L2 and Adam.
// - FineStep/0 ("paper"): the paper preset's sizes (batch 4, 256^2 queries on the procedural body,
//   UNet nf 32 at 128^2, widths 256, 64-channel features, 40k scan points per frame).
// - FineStep/1 ("quick"): the quick preset.
// - CoarseStep/0, CoarseStep/1: the coarse stage's step at the same two presets.
// The data is a synthetic long dress (our cloth synthesiser), one batch of frames.
// Counters: step_ms (the step as training runs it, no extra syncs; the iteration time), step_cpu_ms (the
// process's CPU time over that step, all threads: on a shared machine it follows the work, not the load), and per phase
// <phase>_ms (a second, logged step per iteration: rt.finish() around each phase), its share of the
// logged step and, for the network phases, GFLOP/s; sizes (queries, scan_points, joints, ...) so
// that the PyTorch peer (bench/torch_train_step.py, scripts/bench_vs_torch.sh) runs the same shapes.
// SKIRT_BENCH_STEP_PRESETS=quick limits the run to one preset; SKIRT_BENCH_STEP_CONFIG='{"fine":
// {"unet_nf": 16}}' applies config overrides to every preset (for sizing a preset).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "body/procedural_body.hpp"
#include "io/json_config.hpp"
#include "model/config.hpp"
#include "model/networks.hpp"
#include "model/stage.hpp"
#include "model/subject.hpp"
#include "nn/adam.hpp"
#include "runtime/phase_log.hpp"
#include "runtime/runtime.hpp"
#include "synth/sequence.hpp"

using namespace skirt;
using namespace skirt::model;
using skirt::bench::Clock;
using skirt::bench::rt;
using skirt::bench::seconds_since;

namespace {

double ms_since(Clock::time_point t0) { return 1e3 * seconds_since(t0); }

double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * ts.tv_sec + 1e-6 * ts.tv_nsec;
}

const char* preset_name(int64_t i) { return i == 0 ? "paper" : "quick"; }

bool preset_enabled(const char* name) {
  const char* e = std::getenv("SKIRT_BENCH_STEP_PRESETS");
  return !e || std::string(e).find(name) != std::string::npos;
}

// One batch of synthetic long-dress frames (scan points at the preset's count), made once per preset.
const Capture& capture(const ModelConfig& cfg) {
  static std::map<std::string, Capture> cache;
  const std::string key = cfg.preset + "/" + std::to_string(cfg.batch) + "/" + std::to_string(cfg.scan_points);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  synth::SynthOptions so;
  so.outfit = synth::OutfitKind::kLongDress;
  so.frames = cfg.batch;
  so.settle_frames = 8;
  so.scan.points = cfg.scan_points;
  Capture cap;
  cap.body = body::make_procedural_body();
  synth::SequenceSynth sy(cap.body, so);
  sy.run(synth::Split::kTrain, [&](const synth::FrameState& st) {
    CaptureFrame f;
    f.name = "f" + std::to_string(st.index);
    f.scan_points = st.scan.points;
    f.scan_normals = st.scan.normals;
    f.pose = st.pose;
    f.trans = st.trans;
    cap.frames.push_back(f);
  });
  return cache.emplace(key, std::move(cap)).first->second;
}

// The FLOPs of a phase's network work (forward multiply-adds; backward counted as 2x).
struct PhaseFlops {
  double unet = 0, decoder = 0, lbs = 0;
};

void report(benchmark::State& state, const std::vector<double>& step_ms, const std::vector<double>& cpu_ms,
            const std::vector<PhaseLog>& logs, const PhaseFlops& fl) {
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  state.counters["step_ms"] = median(step_ms);
  state.counters["step_cpu_ms"] = median(cpu_ms);
  std::map<std::string, std::vector<double>> per;
  std::vector<double> sums;
  for (const auto& l : logs) {
    double s = 0;
    for (const auto& [k, v] : l.ms) per[k].push_back(v), s += v;
    sums.push_back(s);
  }
  const double total = median(sums);
  state.counters["phase_sum_ms"] = total;
  for (const auto& [k, v] : per) {
    const double m = median(v);
    state.counters[k + "_ms"] = m;
    state.counters[k + "_share"] = total > 0 ? m / total : 0;
    double f = 0;
    if (k == "unet_fwd") f = fl.unet;
    if (k == "unet_bwd") f = 2 * fl.unet;
    if (k == "decoder_fwd") f = fl.decoder;
    if (k == "decoder_bwd") f = 2 * fl.decoder;
    if (k == "lbs_fwd") f = fl.lbs;
    if (k == "lbs_bwd") f = 2 * fl.lbs;
    if (f > 0 && m > 0) state.counters[k + "_GFLOP_per_s"] = f / (m * 1e6);
  }
}

// Runs warm-up steps, then per iteration one plain step (timed) and one logged step (phases).
template <class StepFn>
void run_steps(benchmark::State& state, StepFn step, const PhaseFlops& fl) {
  for (int i = 0; i < 2; ++i) step();  // kernel builds, scratch growth, allocator warm-up
  rt().finish();
  std::vector<double> step_ms, cpu_ms;
  std::vector<PhaseLog> logs;
  for (auto _ : state) {
    auto t0 = Clock::now();
    const double c0 = process_cpu_ms();
    step();
    rt().finish();
    const double ms = ms_since(t0);
    step_ms.push_back(ms);
    cpu_ms.push_back(process_cpu_ms() - c0);
    state.SetIterationTime(ms * 1e-3);
    PhaseLog log;
    rt().set_phase_log(&log);
    step();
    rt().set_phase_log(nullptr);
    logs.push_back(log);
  }
  report(state, step_ms, cpu_ms, logs, fl);
  // SKIRT_BENCH_KERNELS=1: one more step with every launch timed alone, as a table on stderr.
  if (std::getenv("SKIRT_BENCH_KERNELS")) {
    KernelLog klog;
    rt().set_kernel_log(&klog);
    const auto t0 = Clock::now();
    step();
    rt().finish();
    const double wall = ms_since(t0);
    rt().set_kernel_log(nullptr);
    std::fprintf(stderr, "step per kernel (the step took %.1f ms):\n%s", wall, klog.table().c_str());
  }
}

void sizes(benchmark::State& state, const ModelConfig& cfg, const Subject& s, int Q, const FrameStore& st) {
  state.counters["batch"] = cfg.batch;
  state.counters["queries"] = Q;
  state.counters["scan_points"] = st.counts.empty() ? 0 : st.counts[0];
  state.counters["joints"] = s.joints();
  state.counters["posmap_res"] = cfg.fine.posmap_res;
  state.counters["unet_nf"] = cfg.fine.unet_nf;
  state.counters["pose_feat"] = cfg.fine.pose_feat;
  state.counters["geom_feat"] = cfg.fine.geom_feat;
  state.counters["geom_map_res"] = cfg.fine.geom_map_res;
  state.counters["width"] = cfg.fine.width;
  state.counters["lbs_width"] = cfg.fine.lbs_width;
  state.counters["lbs_pe_freqs"] = cfg.fine.lbs_pe_freqs;
  state.counters["coarse_width"] = cfg.coarse.width;
  state.counters["coarse_code_dim"] = cfg.coarse.code_dim;
}

// What both step benchmarks set up: the preset's config, capture, subject, frame store and one batch.
struct StepSetup {
  ModelConfig cfg;
  const Capture* cap = nullptr;
  std::unique_ptr<Subject> subject;
  FrameStore st;
  std::vector<int> idx;
};

// False (the benchmark skipped) when the preset is not selected.
bool prepare(benchmark::State& state, bool coarse, StepSetup& s) {
  const char* name = preset_name(state.range(0));
  if (!preset_enabled(name)) {
    state.SkipWithError("preset not selected (SKIRT_BENCH_STEP_PRESETS)");
    return false;
  }
  state.SetLabel(name);
  const char* over = std::getenv("SKIRT_BENCH_STEP_CONFIG");
  s.cfg = make_config(name, "skirt", over ? io::parse_json(over, "SKIRT_BENCH_STEP_CONFIG") : io::json(),
                      "SKIRT_BENCH_STEP_CONFIG");
  s.cap = &capture(s.cfg);
  s.subject = std::make_unique<Subject>(rt(), s.cap->body, s.cap->betas, s.cfg);
  const bool reproj = !coarse && s.cfg.predicts_weights() && s.cfg.loss.reproj > 0;
  s.st = make_frame_store(rt(), *s.subject, s.cap->frames, s.cfg.scan_points, s.cfg.seed, coarse, reproj);
  s.idx.resize(s.cfg.batch);
  for (int i = 0; i < s.cfg.batch; ++i) s.idx[i] = i % s.st.frames();
  sizes(state, s.cfg, *s.subject, (coarse ? s.subject->coarse() : s.subject->fine()).Q, s.st);
  return true;
}

void BM_FineStep(benchmark::State& state) {
  StepSetup s;
  if (!prepare(state, false, s)) return;
  const ModelConfig& cfg = s.cfg;
  const QueryData& qf = s.subject->fine();
  // The base points: the canonical body stands in for the coarse shape (same cost per step).
  Buffer base = Buffer::from(rt(), qf.bhat);
  const int J = s.subject->joints();
  const field::LbsField fld = build_field(rt(), s.cap->body, cfg);
  Buffer w_field(rt(), static_cast<size_t>(J) * qf.Q * sizeof(float));
  fld.query(rt(), base.mem(), qf.Q, qf.Q, w_field.mem());
  FineNet fn(cfg, J);
  fn.allocate(rt());
  fn.bind(rt(), qf, cfg.batch);
  Stage stage(rt(), cfg, *s.subject, std::make_unique<FineStageNetwork>(rt(), fn),
              fine_stage_inputs(cfg, qf, cfg.batch, base, &w_field));
  nn::Adam adam(rt(), fn.store(), adam_options(cfg));
  // An epoch past every warm-up, so the normal term, the adaptive weights and all losses run.
  const int epoch = cfg.fine.epochs - 1;
  const double n = double(qf.Q) * cfg.batch;
  PhaseFlops fl;
  fl.unet = double(fn.unet_flops());
  fl.decoder = fn.decoder_flops_per_point() * n;
  fl.lbs = fn.lbs_flops_per_point() * n;
  run_steps(
      state,
      [&] {
        train_step(rt(), stage, s.st, s.idx, epoch, adam, fn.store(), fn.code_offset(), fn.code_size(),
                   cfg.loss.latent);
      },
      fl);
  // Adam is memory-bound: per parameter it reads p, g, m, v and writes p, m, v and the zeroed g.
  const double params = double(fn.store().n_params());
  state.counters["params"] = params;
  if (state.counters.count("adam_ms") && state.counters["adam_ms"] > 0)
    state.counters["adam_GB_per_s"] = params * 32.0 / (state.counters["adam_ms"] * 1e6);
}

void BM_CoarseStep(benchmark::State& state) {
  StepSetup s;
  if (!prepare(state, true, s)) return;
  const ModelConfig& cfg = s.cfg;
  const QueryData& qc = s.subject->coarse();
  CoarseNet cn(cfg);
  cn.allocate(rt());
  cn.bind(rt(), qc, cfg.batch);
  Stage stage(rt(), cfg, *s.subject, std::make_unique<CoarseStageNetwork>(rt(), cn),
              coarse_stage_inputs(qc, cfg.batch));
  nn::Adam adam(rt(), cn.store(), adam_options(cfg));
  PhaseFlops fl;
  fl.decoder = cn.decoder_flops_per_point() * double(qc.Q) * cfg.batch;
  run_steps(
      state,
      [&] {
        train_step(rt(), stage, s.st, s.idx, cfg.coarse.epochs - 1, adam, cn.store(), cn.code_offset(), cn.code_size(),
                   cfg.loss.latent);
      },
      fl);
}

}  // namespace

BENCHMARK(BM_FineStep)->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_CoarseStep)->Arg(0)->Arg(1)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK_MAIN();
