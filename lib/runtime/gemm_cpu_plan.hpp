// gemm_cpu_plan.hpp: internal to the GEMM room: how kernels/gemm_cpu.cl is launched for one shape
// (micro-tile, k block, driver, rows per work-item), shared by gemm.cpp and gemm_conv.cpp.
#pragma once

#include <cstddef>
#include <string>

#include "runtime/cl.hpp"
#include "runtime/gemm.hpp"

namespace skirt {
class Runtime;
struct DeviceInfo;
namespace detail {

struct CpuPlan {
  // Micro-tile 16*mv x nr (cpu_plan shapes it to the registers) and k block: -D defines, one program each.
  size_t mv = 2, nr = 12, kc = 128;
  bool kouter = false;  // small m, long k: k slices of skirt_gemm_cpu_kouter
  size_t rows = 0;      // rows of C per work-item
  size_t slices = 1;    // k slices (kouter only)
  size_t mr() const { return 16 * mv; }
  std::string defines(Trans ta, Trans tb) const {
    return "-DMV=" + std::to_string(mv) + " -DNR=" + std::to_string(nr) + " -DKC=" + std::to_string(kc) +
           (tb == Trans::kYes ? " -DTRANS_B" : "") + (ta == Trans::kYes ? " -DTRANS_A" : "");
  }
};

// The register width (floats) the micro-tile is shaped for: gemm_set_cpu_tile_width's, else the device's
// preferred float vector width (16 where it reports none).
size_t cpu_tile_width(const DeviceInfo& d);
// local: floats of local memory. The k-outer driver packs kc x (rows + nr) there: rows shrink to fit,
// and where not even one micro-tile fits the plan is not k-outer (the caller then falls back).
CpuPlan cpu_plan(const DeviceInfo& device, size_t local, size_t m, size_t n, size_t k, size_t batch,
                 bool trans_a = false);
// Whether a plan's local-memory packs fit (the streaming driver packs kc x mr of A per work-item).
bool cpu_plan_fits(const CpuPlan& p, size_t local);
size_t local_floats(const DeviceInfo& d);
// Checks that a column-major rows x cols matrix (ld, offset, batch stride) lies inside its buffer.
void check_matrix(const char* name, cl_mem m, size_t rows, size_t cols, size_t off, size_t ld, size_t stride,
                  size_t batch);
// Packs op(B) (k x n, not transposed for the callers here unless `defines` say TRANS_B) of `batch`
// matrices into the plan's NR-column panels (skirt_gemm_cpu_pack_b, scratch slot kScratchGemmPackedB).
cl_mem pack_b_cpu(Runtime& rt, const CpuPlan& p, const std::string& defines, size_t n, size_t k, cl_mem b, size_t b_off,
                  size_t ldb, size_t b_zs, size_t batch);

}  // namespace detail
}  // namespace skirt
