// bench_nn.cpp: throughput of the nn room on the default OpenCL device.
// - Decoder/Forward, Decoder/ForwardBackward: SkiRT's shape decoder (133 -> 8 x 256, two heads) at
//   4 x 47,911 points in training mode, in points/s and GFLOP/s (GEMM FLOPs; backward = 2x forward).
//   Each iteration also times the same sequence of GEMM calls alone ("GEMM-only bound"), so
//   ratio = full pass / GEMM-only comes from the same run and conditions.
// - GemmForms: the three GEMM forms a 256 -> 256 layer uses (forward, dX, dW) at the same size.
// - UNet/Forward, UNet/ForwardBackward: UnetNoCond7DS (nf 32, 3 -> 64) at batch 4 x 128^2, in pixels/s
//   and GFLOP/s.
// - ConvLayer/i: one UNet layer alone (batch 4, nf 32) forward and backward with dx, GFLOP/s and ms of
//   each: 0 upconvC7 (3x3, 64 -> 64 at 128^2), 1 upconvC6 (3x3, 128 -> 32 at 64^2), 2 upconvC5 (3x3,
//   256 -> 64 at 32^2), 3 conv2 (4x4 s2, 32 -> 64, 64^2 in), 4 upconv4 (transposed 4x4 s2, 512 -> 128, 8^2 in).
// - ConvGemms: upconvC7's two big products, interleaved in each iteration so their ratio comes from the
//   same moments: the forward (65,536 x 576 -> 64) and the weight gradient (64 x 576 over 65,536 pixels).
// Times are wall clock around rt.finish() (manual time), medians over repetitions.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "bench_support.hpp"
#include "nn/batchnorm.hpp"
#include "nn/conv.hpp"
#include "nn/linear.hpp"
#include "nn/ops.hpp"
#include "nn/shape_decoder.hpp"
#include "nn/unet.hpp"
#include "nn/wgrad.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"
#include "runtime/phase_log.hpp"
#include "runtime/runtime.hpp"

using namespace skirt;
using skirt::bench::Clock;
using skirt::bench::rt;
using skirt::bench::seconds_since;
using skirt::bench::timed;
using namespace skirt::nn;

namespace {

size_t bench_points() {
  const char* e = std::getenv("SKIRT_BENCH_NN_POINTS");  // override for quick runs
  return e ? std::strtoul(e, nullptr, 10) : 4 * 47911;
}

// SKIRT_BENCH_KERNELS=1: runs `pass` once more with every launch timed alone, as a table on stderr.
template <class Fn>
void kernel_table(const char* what, Fn pass) {
  if (!std::getenv("SKIRT_BENCH_KERNELS")) return;
  KernelLog log;
  rt().set_kernel_log(&log);
  pass();
  rt().set_kernel_log(nullptr);
  std::fprintf(stderr, "%s per kernel:\n%s", what, log.table().c_str());
}

// The decoder and a GEMM-only replica of its calls (same shapes, same call forms as Linear).
struct DecoderBench {
  ParameterStore store{1};
  ShapeDecoder dec;
  size_t n;
  PointTensor dc, dn;
  // GEMM-only buffers: one input/output pair big enough for every layer.
  PointTensor gx, gy, gdx;
  struct Shape {
    size_t in, out;
  };
  std::vector<Shape> shapes;
  explicit DecoderBench(size_t points) : dec(store, ShapeDecoderConfig{}, "dec"), n(points) {
    store.allocate(rt());
    dec.resize(rt(), n);
    std::vector<float> x(dec.input_rows() * n);
    for (size_t i = 0; i < 133 * n; ++i) x[i] = float((i * 2654435761u) % 1000) / 500.f - 1.f;
    upload(rt(), dec.input(), x);
    dc = PointTensor(rt(), 3, n);
    dn = PointTensor(rt(), 3, n);
    std::vector<float> g(3 * n, 1e-3f);
    dc.upload(rt(), g);
    dn.upload(rt(), g);
    const size_t ip = dec.input_rows(), w = 256;
    shapes = {{ip, w}, {w, w}, {w, w}, {w, w}, {ip + w, w}, {w, w}, {w, w}, {w, 3}, {w, w}, {w, w}, {w, 3}};
    gx = PointTensor(rt(), ip + w, n);
    gy = PointTensor(rt(), w, n);
    gdx = PointTensor(rt(), ip + w, n);
  }
  void gemm_only(bool backward) {
    const size_t m = gx.ld;
    for (const auto& s : shapes) {
      gemm(rt(), Trans::kNo, Trans::kYes, m, s.out, s.in, 1.f, gx.buf.mem(), 0, m, store.params(), 0, s.out, 0.f,
           gy.buf.mem(), 0, m);
      if (backward) {
        // dW as Linear computes it (outer_accumulate), dX as a plain GEMM.
        outer_accumulate(rt(), gx.rows(0, s.in), gy.rows(0, s.out), store.grads(), 0);
        gemm(rt(), Trans::kNo, Trans::kNo, m, s.in, s.out, 1.f, gy.buf.mem(), 0, m, store.params(), 0, s.out, 0.f,
             gdx.buf.mem(), 0, m);
      }
    }
  }
};

void run_decoder(benchmark::State& state, bool backward) {
  DecoderBench b(bench_points());
  const double flops = double(b.dec.gemm_flops_per_point()) * double(b.n) * (backward ? 3.0 : 1.0);
  // Warm-up compiles every kernel and CLBlast program.
  b.dec.forward(rt(), true);
  if (backward) b.dec.backward(rt(), b.dc.view(), b.dn.view(), true);
  b.gemm_only(backward);
  rt().finish();
  double full = 0, gemm_only = 0, fwd_gemm_only = 0;
  std::vector<double> fwd_runs;
  for (auto _ : state) {
    auto t0 = Clock::now();
    b.dec.forward(rt(), true);
    if (backward) {
      b.store.zero_grad(rt());
      b.dec.backward(rt(), b.dc.view(), b.dn.view(), true);
    }
    rt().finish();
    const double t = seconds_since(t0);
    state.SetIterationTime(t);
    full += t;
    auto t1 = Clock::now();
    b.gemm_only(backward);
    rt().finish();
    gemm_only += seconds_since(t1);
    // The bound's forward GEMM-only time varies +-15 % run to run on a shared host: its median over
    // three runs per iteration (a single run made the fwd+bwd ratio swing 1.06-1.64).
    for (int r = 0; r < 3; ++r) {
      auto t2 = Clock::now();
      b.gemm_only(false);
      rt().finish();
      fwd_runs.push_back(seconds_since(t2));
    }
  }
  std::sort(fwd_runs.begin(), fwd_runs.end());
  fwd_gemm_only = fwd_runs[fwd_runs.size() / 2] * double(state.iterations());
  const double it = double(state.iterations());
  state.counters["points_per_s"] = double(b.n) * it / full;
  state.counters["GFLOP_per_s"] = flops * it / full * 1e-9;
  state.counters["gemm_only_ms"] = gemm_only / it * 1e3;
  state.counters["gemm_GFLOP_per_s"] = flops * it / gemm_only * 1e-9;
  state.counters["ratio_full_to_gemm"] = full / gemm_only;
  // The bound: 1x (forward) or 3x (forward + backward) the forward GEMM-only time (median run).
  state.counters["ratio_to_fwd_gemm_bound"] = full / ((backward ? 3.0 : 1.0) * fwd_gemm_only);
  kernel_table(backward ? "decoder forward+backward" : "decoder forward", [&] {
    b.dec.forward(rt(), true);
    if (backward) b.dec.backward(rt(), b.dc.view(), b.dn.view(), true);
  });
}

void BM_DecoderForward(benchmark::State& s) { run_decoder(s, false); }
void BM_DecoderForwardBackward(benchmark::State& s) { run_decoder(s, true); }

// The GEMM forms of a 256 -> 256 layer: 0 forward (NoYes), 1 dX (NoNo), 2 dW as gemm(YesNo) (CLBlast's
// own transposes), 3 dW as Linear computes it (outer_accumulate: our transposes + fast-form GEMM);
// 4 and 5 are its parts: the fast-form GEMM alone and one transpose.
void BM_GemmForms(benchmark::State& state) {
  const size_t n = bench_points(), k = 256, o = 256;
  PointTensor x(rt(), k, n), y(rt(), o, n);
  ParameterStore store;
  Linear lin(store, "l", k, o);
  store.allocate(rt());
  Buffer w(rt(), k * o * sizeof(float));
  w.fill(rt(), 0.01f);
  const size_t m = x.ld;
  auto call = [&] {
    switch (state.range(0)) {
      case 0:
        gemm(rt(), Trans::kNo, Trans::kYes, m, o, k, 1.f, x.buf.mem(), 0, m, w.mem(), 0, o, 0.f, y.buf.mem(), 0, m);
        break;
      case 1:
        gemm(rt(), Trans::kNo, Trans::kNo, m, k, o, 1.f, y.buf.mem(), 0, m, w.mem(), 0, o, 0.f, x.buf.mem(), 0, m);
        break;
      case 2:
        gemm(rt(), Trans::kYes, Trans::kNo, o, k, m, 1.f, y.buf.mem(), 0, m, x.buf.mem(), 0, m, 1.f, w.mem(), 0, o);
        break;
      case 3:  // Linear's path (outer_accumulate: our transposes + fast-form GEMM)
        lin.backward(rt(), x.view(), y.view(), nullptr, false, false);
        break;
      case 5: {  // diagnostics: one transpose of a [256][m] operand
        cl_kernel kt = rt().kernel("nn_wgrad", "skirt_nn_transpose");
        set_args(kt, x.buf.mem(), cl_uint(0), cl_uint(m), cl_uint(k), cl_uint(m), y.buf.mem(), cl_uint(k), cl_uint(m));
        launch2d(rt(), kt, m, k, 16, 16);
        break;
      }
      case 4:  // diagnostics: the fast-form GEMM alone, on [m][256] operands
        gemm(rt(), Trans::kNo, Trans::kYes, o, k, m, 1.f, y.buf.mem(), 0, o, x.buf.mem(), 0, k, 1.f, w.mem(), 0, o);
        break;
    }
  };
  call();
  rt().finish();
  for (auto _ : state) {
    auto t0 = Clock::now();
    call();
    rt().finish();
    state.SetIterationTime(seconds_since(t0));
  }
  state.counters["GFLOP_per_s"] =
      benchmark::Counter(2e-9 * double(m) * k * o, benchmark::Counter::kIsIterationInvariantRate);
}

void run_unet(benchmark::State& state, bool backward) {
  ParameterStore store(2);
  UNet unet(store, UNetConfig{}, "unet");
  store.allocate(rt());
  const size_t B = 4;
  unet.resize(rt(), B);
  std::vector<float> x(B * 3 * 128 * 128);
  for (size_t i = 0; i < x.size(); ++i) x[i] = float((i * 2654435761u) % 1000) / 1000.f;
  upload(rt(), unet.input(), x);
  MapTensor dy(rt(), B, 64, 128, 128);
  dy.buf.fill(rt(), 1e-3f);
  auto pass = [&] {
    unet.forward(rt(), true);
    if (backward) {
      store.zero_grad(rt());
      unet.backward(rt(), dy.view());
    }
    rt().finish();
  };
  // The reference rate in the same run: the tuned GEMM's fast form at the decoder's 50,048 x 256 -> 256.
  const size_t gm = 50048, gk = 256;
  PointTensor gx(rt(), gk, gm), gy(rt(), gk, gm);
  auto ref_gemm = [&] {
    gemm(rt(), Trans::kNo, Trans::kYes, gm, gk, gk, 1.f, gx.buf.mem(), 0, gm, store.params(), 0, gk, 0.f, gy.buf.mem(),
         0, gm);
    rt().finish();
  };
  pass();
  ref_gemm();
  double total = 0, gemm_t = 0;
  for (auto _ : state) {
    const double t = timed(pass);
    state.SetIterationTime(t);
    total += t;
    gemm_t += timed(ref_gemm);
  }
  const double flops = double(unet.flops()) * (backward ? 3.0 : 1.0);
  const double it = double(state.iterations());
  state.counters["gemm_GFLOP_per_s"] = 2e-9 * double(gm) * gk * gk * it / gemm_t;
  state.counters["share_of_gemm_rate"] = (flops * it / total) / (2.0 * double(gm) * gk * gk * it / gemm_t);
  state.counters["pixels_per_s"] =
      benchmark::Counter(double(B * 128 * 128), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP_per_s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  kernel_table(backward ? "UNet forward+backward" : "UNet forward", pass);
}

void BM_ConvLayer(benchmark::State& state) {
  struct L {
    size_t cin, cout, size;
    int ks, st, pd;
    bool transposed, bias;
  };
  const L layers[] = {{64, 64, 128, 3, 1, 1, false, true},
                      {128, 32, 64, 3, 1, 1, false, true},
                      {256, 64, 32, 3, 1, 1, false, true},
                      {32, 64, 64, 4, 2, 1, false, false},
                      {512, 128, 8, 4, 2, 1, true, false}};
  const L& l = layers[state.range(0)];
  const size_t B = 4;
  ParameterStore store(3);
  std::unique_ptr<Conv2d> conv;
  std::unique_ptr<ConvTranspose2d> convt;
  size_t out = 0;
  if (l.transposed) {
    convt = std::make_unique<ConvTranspose2d>(store, "c", l.cin, l.cout, l.ks, l.st, l.pd, l.bias);
    out = convt->out_size(l.size);
  } else {
    conv = std::make_unique<Conv2d>(store, "c", l.cin, l.cout, l.ks, l.st, l.pd, l.bias);
    out = conv->out_size(l.size);
  }
  store.allocate(rt());
  MapTensor x(rt(), B, l.cin, l.size, l.size), dx(rt(), B, l.cin, l.size, l.size);
  MapTensor y(rt(), B, l.cout, out, out), dy(rt(), B, l.cout, out, out);
  x.buf.fill(rt(), 0.5f);
  dy.buf.fill(rt(), 1e-3f);
  const MapView dxv = dx.view();
  auto fwd = [&] { conv ? conv->forward(rt(), x.view(), y.view()) : convt->forward(rt(), x.view(), y.view()); };
  auto bwd = [&] {
    conv ? conv->backward(rt(), x.view(), dy.view(), &dxv) : convt->backward(rt(), x.view(), dy.view(), &dxv);
  };
  fwd();
  bwd();
  rt().finish();
  double tf = 0, tb = 0;
  for (auto _ : state) {
    const double a = timed([&] {
      fwd();
      rt().finish();
    });
    const double b = timed([&] {
      bwd();
      rt().finish();
    });
    tf += a;
    tb += b;
    state.SetIterationTime(a + b);
  }
  const double it = double(state.iterations());
  const double flops = conv ? double(conv->flops(B, out, out)) : double(convt->flops(B, l.size, l.size));
  state.counters["fwd_ms"] = 1e3 * tf / it;
  state.counters["bwd_ms"] = 1e3 * tb / it;
  state.counters["fwd_GFLOP_per_s"] = 1e-9 * flops * it / tf;
  state.counters["bwd_GFLOP_per_s"] = 2e-9 * flops * it / tb;
}

void BM_ConvGemms(benchmark::State& state) {
  const size_t P = 4 * 128 * 128, K = 576, co = 64;
  PointTensor col(rt(), K, P), rows(rt(), co, P), y(rt(), co, P);
  col.buf.fill(rt(), 0.01f);
  rows.buf.fill(rt(), 0.01f);
  Buffer w(rt(), K * co * sizeof(float));
  w.fill(rt(), 0.01f);
  auto fwd = [&] {
    gemm(rt(), Trans::kNo, Trans::kNo, col.ld, co, K, 1.f, col.buf.mem(), 0, col.ld, w.mem(), 0, K, 0.f, y.buf.mem(), 0,
         y.ld);
    rt().finish();
  };
  auto wgrad = [&] {
    outer_accumulate(rt(), rows.view(), col.view(), w.mem(), 0);
    rt().finish();
  };
  fwd();
  wgrad();
  double tf = 0, tw = 0;
  for (auto _ : state) {
    const double a = timed(fwd), b = timed(wgrad);
    tf += a;
    tw += b;
    state.SetIterationTime(a + b);
  }
  const double fl = 2.0 * double(P) * K * co * double(state.iterations());
  state.counters["fwd_GFLOP_per_s"] = 1e-9 * fl / tf;
  state.counters["wgrad_GFLOP_per_s"] = 1e-9 * fl / tw;
  state.counters["wgrad_over_fwd_rate"] = tf / tw;
}

void BM_UNetForward(benchmark::State& s) { run_unet(s, false); }
void BM_UNetForwardBackward(benchmark::State& s) { run_unet(s, true); }

}  // namespace

BENCHMARK(BM_GemmForms)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(5)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(BM_DecoderForward)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_DecoderForwardBackward)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_ConvLayer)->DenseRange(0, 4)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_ConvGemms)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_UNetForward)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_UNetForwardBackward)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_MAIN();

namespace {
// Diagnostics: the pieces of one hidden decoder layer at the benchmark size. 0: Linear forward with its
// weights at offset 0 of the store, 1: at a nonzero offset, 2: BN + softplus forward (train), 3: BN
// backward, 4: softplus forward alone, 5: BN forward (train) without the activation.
void BM_LayerParts(benchmark::State& state) {
  const size_t n = bench_points(), w = 256;
  ParameterStore store;
  if (state.range(0) == 1) store.add("dummy", 16);
  Linear lin(store, "l", w, w);
  BatchNorm bn(store, "bn", w, true);
  store.allocate(rt());
  PointTensor x(rt(), w, n), y(rt(), w, n), h(rt(), w, n);
  x.buf.fill(rt(), 0.5f);
  const Activation sp = Activation::softplus(100.f, 20.f);
  auto call = [&] {
    switch (state.range(0)) {
      case 0:
      case 1:
        lin.forward(rt(), x.view(), y.view(), false);
        break;
      case 2:
        bn.forward(rt(), x.view(), h.view(), true, sp, long(lin.bias_offset()));
        break;
      case 3:
        bn.backward(rt(), x.view(), h.view(), y.view(), true, sp, long(lin.bias_offset()));
        break;
      case 5:
        bn.forward(rt(), x.view(), h.view(), true, Activation::none(), long(lin.bias_offset()));
        break;
      default:
        act_forward(rt(), sp, x.view(), h.view());
    }
  };
  bn.forward(rt(), x.view(), h.view(), true, sp);
  call();
  rt().finish();
  for (auto _ : state) {
    auto t0 = Clock::now();
    call();
    rt().finish();
    state.SetIterationTime(seconds_since(t0));
  }
}
}  // namespace
BENCHMARK(BM_LayerParts)->DenseRange(0, 5)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
