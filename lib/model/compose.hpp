// compose.hpp: the composition step of SkiRT/POP on device (kernels/model_compose.cl): blended joint
// transforms applied to the base points plus scaled local residuals, normals rotated and normalised,
// the displacement field for L_rgl and the reprojection residual for L_reproj, with the backward pass
// to the decoder outputs and the skinning weights. Also the layout bridges between the network side
// (channel-first [C][ld], point j = f*Q + i) and the geometry side (frame-major [f][C][gpad]).
#pragma once

#include <vector>

#include "runtime/cl.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::model {

// A strided per-point field: element (frame f, channel c, point i) at mem[f*fs + c*cs + i].
// fs = 0 shares one copy among all frames (fixed per-query data).
struct Strided {
  cl_mem mem = nullptr;
  unsigned fs = 0, cs = 0;
};

struct ComposeArgs {
  unsigned Q = 0, frames = 0, J = 0;  // queries per frame, frames, joints
  float scaling = 0.02f;              // transf_scaling
  cl_mem A = nullptr;                 // [frames][J][12] row-major 3x4 canonical -> posed
  Strided w;                          // skinning weights, J channels
  Strided base;                       // base points xhat (coarse points or canonical body), 3 channels
  cl_mem r = nullptr, nh = nullptr;   // decoder residuals and normals, network layout [3][ld]
  unsigned ld = 0;
  bool reproj = false;  // compute e = T' [bhat; 1] - b
  Strided bhat, b;      // canonical and posed body points at the queries
  unsigned gpad = 0;    // geometry-layout points per frame slot
};

// Forward: x, n, disp (and e with reproj) in geometry layout [frames][3][gpad]; with w_geo (not null)
// also copies the weights there ([frames][J][gpad]) for L_LBS.
void compose_forward(Runtime& rt, const ComposeArgs& a, cl_mem x, cl_mem n, cl_mem disp, cl_mem e, cl_mem w_geo);

// Backward from geometry-layout gradients dx, dn, ddisp (required), de (with reproj) and dw_geo
// (optional, the L_LBS gradient) to dr, dnh ([3][ld], overwritten) and, when dw is not null, the
// weight gradient dw ([J][ld], overwritten).
void compose_backward(Runtime& rt, const ComposeArgs& a, cl_mem dx, cl_mem dn, cl_mem ddisp, cl_mem de, cl_mem dw_geo,
                      cl_mem dr, cl_mem dnh, cl_mem dw);

// dst[f][c][gpad] = src(f, c, i) for i < Q (C channels).
void to_geometry(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned gpad, cl_mem dst);
// dst[dst_off + (f*Q + i)*C + c] = src(f, c, i): interleaved per point, as vertex buffers are.
void to_interleaved(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned dst_off, cl_mem dst);
// dst[(row0 + c)*ld + f*Q + i] = src(f, c, i): per-query data replicated into network-layout rows; with
// log_floor > 0, log(max(src, log_floor)) instead.
void to_network(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned ld, unsigned row0,
                cl_mem dst, float log_floor = 0.f);

// L_reproj's per-point weights [frames][gpad]: lambda(f, i) (null: 1) where |base_i - bhat_i| <= max_offset
// (metres), 0 elsewhere (loss.reproj_offset: the term only where the clothing is close to the body).
// gated [Q] (null: all): only queries with gated[i] != 0 are gated, the others keep lambda
// (loss.reproj_offset_legs).
void offset_gate(Runtime& rt, unsigned Q, unsigned frames, Strided base, Strided bhat, float max_offset,
                 const cl_mem lambda, const cl_mem gated, unsigned gpad, cl_mem w);
// Its CPU reference (host arrays in the device layouts; lambda and gated may be null).
std::vector<float> offset_gate_cpu(unsigned Q, unsigned frames, const float* base, unsigned base_fs, unsigned base_cs,
                                   const float* bhat, unsigned bhat_fs, unsigned bhat_cs, float max_offset,
                                   const float* lambda, const float* gated, unsigned gpad);

// CPU reference of compose_forward for tests (host arrays in the same layouts as the device args).
struct ComposeHost {
  unsigned Q, frames, J, ld, gpad;
  float scaling;
  const float* A;
  const float* w;
  unsigned w_fs, w_cs;
  const float* base;
  unsigned base_fs, base_cs;
  const float* r;
  const float* nh;
  bool reproj;
  const float* bhat;
  unsigned bhat_fs, bhat_cs;
  const float* b;
  unsigned b_fs, b_cs;
};
void compose_forward_cpu(const ComposeHost& h, std::vector<float>& x, std::vector<float>& n, std::vector<float>& disp,
                         std::vector<float>& e);

}  // namespace skirt::model
