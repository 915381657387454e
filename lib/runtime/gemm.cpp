// gemm.cpp: argument checks and the three routes of gemm(): the skinny-shape kernels, our CPU kernel
// (kernels/gemm_cpu.cl, CPU devices only) and CLBlast.
#include "runtime/gemm.hpp"

#include <clblast.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "runtime/gemm_cpu_plan.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

namespace detail {
namespace {
// A process-wide setting as an int: -1 until first read, then the environment variable's value through
// `parse` (the setter functions below overwrite it).
int setting_from_env(std::atomic<int>& slot, const char* var, int (*parse)(const std::string&)) {
  int v = slot.load();
  if (v >= 0) return v;
  const char* e = std::getenv(var);
  int expected = -1;
  slot.compare_exchange_strong(expected, parse(e ? e : ""));
  return slot.load();
}
// The register widths with a micro-tile family; anything else means "the device's" (0).
int tile_width_or_zero(long v) { return v == 4 || v == 8 || v == 16 ? int(v) : 0; }
// The width the micro-tile is shaped for (SKIRT_GEMM_CPU_VW; 0: the device's).
std::atomic<int> g_tile_width{-1};
}  // namespace

size_t cpu_tile_width(const DeviceInfo& d) {
  const int v = setting_from_env(g_tile_width, "SKIRT_GEMM_CPU_VW",
                                 [](const std::string& s) { return tile_width_or_zero(std::atol(s.c_str())); });
  if (v > 0) return size_t(v);
  // The wider of preferred and native: Intel's CPU runtime prefers 1 (it vectorises across work-items)
  // on an AVX2 machine whose native width is 8; its 16 x 3 tile ran at 0.76x the 16 x 6 one there.
  const size_t w = std::max(d.preferred_vector_width_float, d.native_vector_width_float);
  return w >= 16 || w == 0 ? 16 : w >= 8 ? 8 : 4;
}

CpuPlan cpu_plan(const DeviceInfo& device, size_t local, size_t m, size_t n, size_t k, size_t batch, bool trans_a) {
  const size_t compute_units = device.compute_units;
  CpuPlan p;
  const size_t vw = cpu_tile_width(device);
  if (vw >= 16) {
    // 32 x 12 tiles (24 zmm accumulators) unless 48 x 8 pads the m x n product less (n = 64, 32, 128 over
    // many rows; not the 256 x 256 weight gradients, where 48 rows would pad m by 12 %).
    if (round_up(m, 48) * round_up(n, 8) < round_up(m, 32) * round_up(n, 12)) p.mv = 3, p.nr = 8;
  } else {
    // 16 x 6 with 8-float registers (AVX2: 12 ymm accumulators, 2 for A, 1 broadcast of the 16), 16 x 3
    // with 4-float ones (SSE). The 32 x 12 tile needs 48 ymm: spilled, it ran at half the rate.
    p.mv = 1;
    p.nr = vw >= 8 ? 6 : 3;
  }
  const size_t cu = std::max<size_t>(1, compute_units);
  const size_t fit_rows = local / p.kc > p.nr ? (local / p.kc - p.nr) / p.mr() * p.mr() : 0;
  // Transposed A (weight gradients of any pixel count) only has the k-outer driver.
  p.kouter = batch == 1 && (k >= 4096 || trans_a) && m <= 1024 && fit_rows > 0;
  if (p.kouter) {
    p.rows = std::min(round_up(std::min<size_t>(m, 512), p.mr()), fit_rows);
    const size_t row_tasks = div_up(m, p.rows), want = 8 * cu;
    p.slices = std::clamp<size_t>(div_up(want, row_tasks), 1, std::max<size_t>(1, std::min<size_t>(k / 2048, 64)));
    // Too short a k to split (the small maps' weight gradients, 512 x 4096 over 16 pixels): fewer rows
    // per work-item instead, or one work-item would run the whole product on one core.
    if (row_tasks * p.slices < want) p.rows = std::max(p.mr(), round_up(div_up(m, div_up(want, p.slices)), p.mr()));
  } else {
    // k blocks of at most 128, of even size: a thin last block (k = 144 as 128 + 16) ran at 2/3 speed.
    p.kc = round_up(div_up(k, div_up(k, 128)), 16);  // multiples of 16: at most 8 programs
    // Enough work-items for PoCL to balance (about 8 per compute unit), at most 512 rows each.
    p.rows = round_up(std::clamp<size_t>(div_up(m, 8 * cu), p.mr(), 512), p.mr());
  }
  return p;
}

bool cpu_plan_fits(const CpuPlan& p, size_t local) { return p.kouter || p.kc * p.mr() <= local; }

size_t local_floats(const DeviceInfo& d) { return d.local_mem_bytes / sizeof(float); }

void check_matrix(const char* name, cl_mem m, size_t rows, size_t cols, size_t off, size_t ld, size_t stride,
                  size_t batch) {
  require(m != nullptr, ErrorCode::kInvalidArgument, std::string("gemm: matrix ") + name + " is NULL");
  require(ld >= rows && ld > 0, ErrorCode::kInvalidSize,
          std::string("gemm: leading dimension of ") + name + " (" + std::to_string(ld) + ") < rows (" +
              std::to_string(rows) + ")");
  const size_t last = off + (batch - 1) * stride + (cols - 1) * ld + rows;  // one past the last element
  require(last * sizeof(float) <= mem_bytes(m), ErrorCode::kInvalidSize,
          std::string("gemm: matrix ") + name + " (" + std::to_string(rows) + "x" + std::to_string(cols) + ", ld " +
              std::to_string(ld) + ", offset " + std::to_string(off) + ") does not fit its buffer");
}

cl_mem pack_b_cpu(Runtime& rt, const CpuPlan& p, const std::string& defines, size_t n, size_t k, cl_mem b, size_t b_off,
                  size_t ldb, size_t b_zs, size_t batch) {
  using u32 = cl_uint;
  const size_t ntn = div_up(n, p.nr);
  Buffer& packed = rt.scratch(kScratchGemmPackedB, ntn * p.nr * k * batch * sizeof(float));
  cl_kernel kp = rt.kernel("gemm_cpu", "skirt_gemm_cpu_pack_b", defines);
  set_args(kp, u32(n), u32(k), b, u32(b_off), u32(ldb), u32(b_zs), packed);
  launch3d(rt, kp, {ntn, div_up(k, p.kc), batch}, {1, 1, 1});
  return packed.mem();
}
}  // namespace detail

using detail::check_matrix;
using detail::cpu_plan;
using detail::cpu_plan_fits;
using detail::CpuPlan;
using detail::local_floats;

namespace {

// Skinny shapes go to our kernel below this size (CLBlast's direct kernel is ~30x slower there).
constexpr size_t kSkinnyMax = 16;
std::atomic<bool> g_force_clblast{false};
// GemmCpuKernel as an int; -1 until first read from SKIRT_GEMM_CPU.
std::atomic<int> g_cpu_kernel{-1};

GemmCpuKernel cpu_kernel_mode() {
  return GemmCpuKernel(detail::setting_from_env(g_cpu_kernel, "SKIRT_GEMM_CPU", [](const std::string& s) {
    return int(s == "0" || s == "off"                   ? GemmCpuKernel::kNever
               : s == "1" || s == "on" || s == "always" ? GemmCpuKernel::kAlways
                                                        : GemmCpuKernel::kAuto);
  }));
}

bool fits_u32(size_t v) { return v < (size_t(1) << 32); }

// Whether gemm_cpu runs A^T B as (B^T A)^T: transposed A only has the k-outer driver, whose m must be small.
bool swap_operands(Trans ta, Trans tb, size_t m, size_t n, size_t batch) {
  return ta == Trans::kYes && tb == Trans::kNo && batch == 1 && m > n;
}

// How many slices to split the inner dimension into. On GPUs: enough that the output tiles times
// slices keep every compute unit busy (two work-groups each), with slices of at least 1024 along k.
// On CPUs (PoCL runs a work-group's work-items one after another, each over the whole k range, so
// a long k streams both operands from memory once per work-item): slices of ~1024 along k, whose
// panels stay in the core's L2, as many as k needs (measured on the 256x256, k = 191,744 weight
// gradient: 2 slices 2.2 GFLOP/s).
size_t k_split(Runtime& rt, size_t m, size_t n, size_t k) {
  if (k < 4096) return 1;
  if (rt.info().type & CL_DEVICE_TYPE_CPU) return std::min<size_t>(k / 1024, 512);
  const size_t tiles = div_up(m, 128) * div_up(n, 128);
  const size_t want = 4 * std::max<size_t>(1, rt.info().compute_units);
  if (tiles >= want) return 1;
  return std::min<size_t>({div_up(want, tiles), k / 1024, 64});
}

const char* clblast_status_text(clblast::StatusCode s) {
  switch (s) {
    case clblast::StatusCode::kOpenCLOutOfResources:
      return "out of resources";
    case clblast::StatusCode::kOpenCLOutOfHostMemory:
      return "out of host memory";
    case clblast::StatusCode::kTempBufferAllocFailure:
      return "temporary buffer allocation failed";
    case clblast::StatusCode::kOpenCLBuildProgramFailure:
      return "kernel build failed";
    case clblast::StatusCode::kInvalidLocalThreadsDim:
      return "invalid work-group size (bad tuning parameters?)";
    default:
      return "error";
  }
}

// C = alpha * A * op(B) + beta * C through kernels/gemm_cpu.cl (A not transposed). Returns false, having
// enqueued nothing, where an offset or stride does not fit the kernels' 32-bit arguments.
bool gemm_cpu(Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k, float alpha, cl_mem a, size_t a_off,
              size_t lda, cl_mem b, size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc,
              const GemmBatch& batch) {
  // A^T B with a tall C (conv weight gradients: m = ci*k*k in the thousands, n = co): the k-outer driver
  // runs C^T = B^T A, the same (A^T, B) form with the operands exchanged, and its slice reduction
  // writes C back transposed.
  const bool swap = swap_operands(ta, tb, m, n, batch.count);
  if (swap) {
    std::swap(m, n);
    std::swap(a, b);
    std::swap(a_off, b_off);
    std::swap(lda, ldb);
  }
  const size_t local = local_floats(rt.info());
  const CpuPlan p = cpu_plan(rt.info(), local, m, n, k, batch.count, ta == Trans::kYes);
  const size_t ntn = div_up(n, p.nr);
  for (size_t v : {a_off, b_off, c_off, lda, ldb, ldc, batch.a_stride, batch.b_stride, batch.c_stride, m * n,
                   ntn * p.nr * k * batch.count})
    if (!fits_u32(v)) return false;
  if (ta == Trans::kYes && !p.kouter) return false;  // transposed A: the k-outer driver only
  if (!cpu_plan_fits(p, local)) return false;
  const std::string defines = p.defines(ta, tb);
  using u32 = cl_uint;
  if (!p.kouter) {
    // Pack op(B) once into NR-column panels, then every work-item streams its rows of A against them.
    const cl_mem packed = detail::pack_b_cpu(rt, p, defines, n, k, b, b_off, ldb, batch.b_stride, batch.count);
    cl_kernel km = rt.kernel("gemm_cpu", "skirt_gemm_cpu", defines);
    set_args(km, u32(m), u32(n), u32(k), u32(p.rows), alpha, a, u32(a_off), u32(lda), u32(batch.a_stride), packed, beta,
             c, u32(c_off), u32(ldc), u32(batch.c_stride), LocalMem{p.kc * p.mr() * sizeof(float)});
    launch2d(rt, km, div_up(m, p.rows), batch.count, 1, 1);
    return true;
  }
  // Long k over a small C: k slices into partial products, then their sum (alpha and beta applied there).
  const size_t kslice = round_up(div_up(k, p.slices), p.kc), nsl = div_up(k, kslice), klast = k - (nsl - 1) * kslice;
  const size_t mn = m * n;
  // The B pack holds nc columns of op(B) per k block: within the local memory next to the A pack.
  const size_t apack = p.kc * p.rows;
  const size_t nc =
      std::max<size_t>(p.nr, std::min(round_up(n, p.nr), (local - std::min(local, apack)) / p.kc / p.nr * p.nr));
  if (!fits_u32(nsl * mn) || apack + p.kc * nc > local) return false;
  const size_t a_step = ta == Trans::kNo ? kslice * lda : kslice, b_step = tb == Trans::kNo ? kslice : kslice * ldb;
  Buffer& t = rt.scratch(kScratchGemmSlices, nsl * mn * sizeof(float));
  cl_kernel kk = rt.kernel("gemm_cpu", "skirt_gemm_cpu_kouter", defines);
  set_args(kk, u32(m), u32(n), u32(kslice), u32(klast), u32(p.rows), u32(nc), 1.f, a, u32(a_off), u32(lda), u32(a_step),
           b, u32(b_off), u32(ldb), u32(b_step), 0.f, t, u32(0), u32(m), u32(mn), LocalMem{p.kc * nc * sizeof(float)},
           LocalMem{apack * sizeof(float)});
  launch2d(rt, kk, div_up(m, p.rows), nsl, 1, 1);
  // C is m x n, or n x m when the operands were exchanged (then the slices hold C^T).
  const size_t cm = swap ? n : m, cn = swap ? m : n;
  cl_kernel kr = rt.kernel("util", "skirt_util_sum_slices");
  set_args(kr, t, u32(nsl), u32(cm), u32(cn), alpha, beta, c, u32(c_off), u32(ldc), cl_int{swap});
  launch2d(rt, kr, cm, cn, 64, 4);
  return true;
}

}  // namespace

void gemm_force_clblast(bool on) { g_force_clblast = on; }

void gemm_set_cpu_kernel(GemmCpuKernel mode) { g_cpu_kernel = int(mode); }

void gemm_set_cpu_tile_width(size_t vw) { detail::g_tile_width = detail::tile_width_or_zero(long(vw)); }

GemmCpuKernel gemm_cpu_kernel() { return cpu_kernel_mode(); }

const char* gemm_path(const DeviceInfo& device, Trans ta, Trans tb, size_t m, size_t n, size_t k) {
  (void)tb;
  if (g_force_clblast) return "clblast";
  // On PoCL the CPU kernel beat tuned CLBlast at every op(A)=A shape measured, from 128 x 32 -> 32 to
  // 50,048 x 256 -> 256 and the weight gradient over 191,744 points, and the skinny kernels 4-15x at
  // the 256 -> 3 heads and the small UNet's 16- and 72-column products (bench/NOTES-gemm.md).
  // Only PoCL's and Intel's CPU runtimes by default: the kernel is shaped for one-work-item work-groups,
  // which Intel's compiles to PoCL's 24-FMA zmm micro-kernel; there it ran 2-4x Intel's best CLBlast
  // (bench/NOTES-intel.md). Mesa's llvmpipe (Rusticl) is a CPU device too, but runs work-items as SIMD
  // lanes: there the kernel ran 5x slower than CLBlast and gave wrong results (Mesa 22.3.6, max rel.
  // error 0.24).
  const GemmCpuKernel mode = cpu_kernel_mode();
  const bool one_item_cpu = (device.type & CL_DEVICE_TYPE_CPU) &&
                            (device.pocl || device.platform_name.find("Intel(R) OpenCL") != std::string::npos);
  const bool cpu_device = mode != GemmCpuKernel::kNever && (mode == GemmCpuKernel::kAlways || one_item_cpu);
  const bool skinny = ta == Trans::kNo && (n <= kSkinnyMax || k <= kSkinnyMax);
  // Transposed A only where the k-outer driver runs (the smaller of m and n is small: weight gradients).
  const bool swap = swap_operands(ta, tb, m, n, 1);
  const size_t pm = swap ? n : m, pn = swap ? m : n, local = local_floats(device);
  const CpuPlan p = cpu_plan(device, local, pm, pn, k, 1, ta == Trans::kYes);
  const bool a_ok = (ta == Trans::kNo || p.kouter) && cpu_plan_fits(p, local);
  if (a_ok && cpu_device) return "cpu";
  if (skinny) return "skinny";
  return "clblast";
}

const char* gemm_path(const Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k) {
  return gemm_path(rt.info(), ta, tb, m, n, k);
}

const char* gemm_path(Trans ta, Trans tb, size_t m, size_t n, size_t k) {
  DeviceInfo cpu;
  cpu.type = CL_DEVICE_TYPE_CPU;
  cpu.platform_name = "Portable Computing Language";
  cpu.pocl = true;
  cpu.local_mem_bytes = 512 * 1024;  // PoCL's CPU devices
  return gemm_path(cpu, ta, tb, m, n, k);
}

void gemm(Runtime& rt, Trans ta, Trans tb, size_t m, size_t n, size_t k, float alpha, cl_mem a, size_t a_off,
          size_t lda, cl_mem b, size_t b_off, size_t ldb, float beta, cl_mem c, size_t c_off, size_t ldc,
          const GemmBatch& batch) {
  if (m == 0 || n == 0 || batch.count == 0) return;
  require(k > 0, ErrorCode::kInvalidSize, "gemm: inner dimension k must be > 0");
  const size_t ar = ta == Trans::kNo ? m : k, ac = ta == Trans::kNo ? k : m;
  const size_t br = tb == Trans::kNo ? k : n, bc = tb == Trans::kNo ? n : k;
  check_matrix("A", a, ar, ac, a_off, lda, batch.a_stride, batch.count);
  check_matrix("B", b, br, bc, b_off, ldb, batch.b_stride, batch.count);
  check_matrix("C", c, m, n, c_off, ldc, batch.c_stride, batch.count);
  require(m < (1u << 31) && n < (1u << 31) && k < (1u << 31), ErrorCode::kInvalidSize, "gemm: dimension too large");

  static const bool trace = std::getenv("SKIRT_GEMM_TRACE") != nullptr;
  std::chrono::steady_clock::time_point t0;
  if (trace) {
    rt.finish();
    t0 = std::chrono::steady_clock::now();
  }
  struct Tracer {
    bool on;
    Runtime& rt;
    std::chrono::steady_clock::time_point t0;
    size_t m, n, k, count;
    int ta, tb;
    ~Tracer() {
      if (!on) return;
      rt.finish();
      std::fprintf(stderr, "gemm ta=%d tb=%d m=%zu n=%zu k=%zu batch=%zu: %.3f ms\n", ta, tb, m, n, k, count,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1e3);
    }
  } tracer{trace, rt, t0, m, n, k, batch.count, int(ta), int(tb)};
  const std::string path = gemm_path(rt, ta, tb, m, n, k);
  if (path == "cpu" && gemm_cpu(rt, ta, tb, m, n, k, alpha, a, a_off, lda, b, b_off, ldb, beta, c, c_off, ldc, batch))
    return;
  // A skinny shape the CPU kernel declined (32-bit offsets, local memory) still takes the skinny kernels.
  if (path == "skinny" || (path == "cpu" && ta == Trans::kNo && (n <= kSkinnyMax || k <= kSkinnyMax))) {
    const bool small_n = n <= kSkinnyMax;
    std::string defines = small_n ? "-DSK_N=" + std::to_string(n) : "-DSK_K=" + std::to_string(k);
    if (tb == Trans::kYes) defines += " -DTRANS_B";
    // Rows in float4 when every row offset is 4-aligned (the padded point layout always is).
    const bool vec4 = small_n && m % 4 == 0 && lda % 4 == 0 && ldc % 4 == 0 && a_off % 4 == 0 && c_off % 4 == 0 &&
                      batch.a_stride % 4 == 0 && batch.c_stride % 4 == 0;
    const char* name = small_n ? (vec4 ? "skirt_gemm_small_n4" : "skirt_gemm_small_n") : "skirt_gemm_small_k";
    cl_kernel kern = rt.kernel("gemm_skinny", name, defines);
    const cl_uint other = static_cast<cl_uint>(small_n ? k : n);
    set_args(kern, cl_uint(m), other, alpha, a, cl_uint(a_off), cl_uint(lda), cl_uint(batch.a_stride), b,
             cl_uint(b_off), cl_uint(ldb), cl_uint(batch.b_stride), beta, c, cl_uint(c_off), cl_uint(ldc),
             cl_uint(batch.c_stride));
    launch2d(rt, kern, vec4 ? m / 4 : m, batch.count, 64, 1);
    return;
  }

  const auto cta = ta == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  const auto ctb = tb == Trans::kNo ? clblast::Transpose::kNo : clblast::Transpose::kYes;
  clblast::StatusCode s;
  const size_t slices = batch.count == 1 ? k_split(rt, m, n, k) : 1;
  if (slices > 1) {
    // A long inner dimension over few output tiles (the weight gradients: out x in summed over all
    // points) would run on one or two work-groups: split k into slices computed as one strided batch
    // of partial products, then sum them.
    const size_t kc = round_up(div_up(k, slices), 128), full = k / kc, rem = k - full * kc;
    const size_t nsl = full + (rem ? 1 : 0), mn = m * n;
    Buffer& t = rt.scratch(kScratchGemmSlices, nsl * mn * sizeof(float));
    const size_t a_step = ta == Trans::kNo ? kc * lda : kc, b_step = tb == Trans::kNo ? kc : kc * ldb;
    s = clblast::GemmStridedBatched<float>(clblast::Layout::kColMajor, cta, ctb, m, n, kc, 1.f, a, a_off, lda, a_step,
                                           b, b_off, ldb, b_step, 0.f, t.mem(), 0, m, mn, full, rt.queue_ptr(),
                                           nullptr);
    if (s == clblast::StatusCode::kSuccess && rem)
      s = clblast::Gemm<float>(clblast::Layout::kColMajor, cta, ctb, m, n, rem, 1.f, a, a_off + full * a_step, lda, b,
                               b_off + full * b_step, ldb, 0.f, t.mem(), full * mn, m, rt.queue_ptr(), nullptr);
    if (s == clblast::StatusCode::kSuccess) {
      cl_kernel kr = rt.kernel("util", "skirt_util_sum_slices");
      set_args(kr, t, cl_uint(nsl), cl_uint(m), cl_uint(n), alpha, beta, c, cl_uint(c_off), cl_uint(ldc), cl_int{0});
      launch2d(rt, kr, m, n, 64, 4);
      return;
    }
  } else if (batch.count == 1) {
    s = clblast::Gemm<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda, b, b_off, ldb, beta,
                             c, c_off, ldc, rt.queue_ptr(), nullptr);
  } else {
    s = clblast::GemmStridedBatched<float>(clblast::Layout::kColMajor, cta, ctb, m, n, k, alpha, a, a_off, lda,
                                           batch.a_stride, b, b_off, ldb, batch.b_stride, beta, c, c_off, ldc,
                                           batch.c_stride, batch.count, rt.queue_ptr(), nullptr);
  }
  if (s != clblast::StatusCode::kSuccess) {
    const bool oom = s == clblast::StatusCode::kOpenCLOutOfResources ||
                     s == clblast::StatusCode::kOpenCLOutOfHostMemory ||
                     s == clblast::StatusCode::kTempBufferAllocFailure;
    fail(oom ? ErrorCode::kOutOfMemory : ErrorCode::kDevice,
         "CLBlast GEMM " + std::to_string(m) + "x" + std::to_string(n) + "x" + std::to_string(k) +
             " failed: " + clblast_status_text(s) + " (status " + std::to_string(static_cast<int>(s)) + ")");
  }
}

}  // namespace skirt
