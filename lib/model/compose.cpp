// compose.cpp: launches of kernels/model_compose.cl and the CPU reference of the forward pass.
#include "model/compose.hpp"

#include <cmath>

#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

// Absent optional buffers are bound as the runtime's small dummy (rt.or_dummy): some drivers refuse null.
void compose_forward(Runtime& rt, const ComposeArgs& a, cl_mem x, cl_mem n, cl_mem disp, cl_mem e, cl_mem w_geo) {
  require(a.Q > 0 && a.frames > 0 && a.J > 0 && a.A && a.w.mem && a.base.mem && a.r && a.nh && x && n && disp,
          ErrorCode::kInvalidArgument, "compose_forward: missing inputs");
  require(!a.reproj || (a.bhat.mem && a.b.mem && e), ErrorCode::kInvalidArgument,
          "compose_forward: reprojection needs bhat, b and e");
  cl_kernel k = rt.kernel("model_compose", "skirt_model_compose_forward");
  set_args(k, a.Q, a.frames, a.J, a.scaling, a.A, a.w.mem, a.w.fs, a.w.cs, a.base.mem, a.base.fs, a.base.cs, a.r, a.nh,
           a.ld, rt.or_dummy(a.bhat.mem), a.bhat.fs, a.bhat.cs, rt.or_dummy(a.b.mem), a.b.fs, a.b.cs, cl_int(a.reproj),
           a.gpad, x, n, disp, rt.or_dummy(e), rt.or_dummy(w_geo), cl_int(w_geo != nullptr));
  launch2d(rt, k, a.Q, a.frames, 64, 1);
}

void compose_backward(Runtime& rt, const ComposeArgs& a, cl_mem dx, cl_mem dn, cl_mem ddisp, cl_mem de, cl_mem dw_geo,
                      cl_mem dr, cl_mem dnh, cl_mem dw) {
  require(dx && dn && ddisp && dr && dnh && (!a.reproj || de), ErrorCode::kInvalidArgument,
          "compose_backward: missing gradient buffers");
  cl_kernel k = rt.kernel("model_compose", "skirt_model_compose_backward");
  set_args(k, a.Q, a.frames, a.J, a.scaling, a.A, a.w.mem, a.w.fs, a.w.cs, a.base.mem, a.base.fs, a.base.cs, a.r, a.nh,
           a.ld, rt.or_dummy(a.bhat.mem), a.bhat.fs, a.bhat.cs, cl_int(a.reproj), a.gpad, dx, dn, ddisp,
           rt.or_dummy(de), rt.or_dummy(dw_geo), cl_int(dw_geo != nullptr), dr, dnh, rt.or_dummy(dw),
           cl_int(dw != nullptr));
  launch2d(rt, k, a.Q, a.frames, 64, 1);
}

void to_geometry(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned gpad, cl_mem dst) {
  cl_kernel k = rt.kernel("model_compose", "skirt_model_to_geometry");
  set_args(k, Q, frames, C, src.mem, src.fs, src.cs, gpad, dst);
  launch2d(rt, k, Q, frames, 64, 1);
}

void offset_gate(Runtime& rt, unsigned Q, unsigned frames, Strided base, Strided bhat, float max_offset,
                 const cl_mem lambda, const cl_mem gated, unsigned gpad, cl_mem w) {
  cl_kernel k = rt.kernel("model_compose", "skirt_model_offset_gate");
  // absent inputs get w as a placeholder argument (never read)
  set_args(k, Q, frames, base.mem, base.fs, base.cs, bhat.mem, bhat.fs, bhat.cs, max_offset * max_offset,
           lambda ? lambda : w, cl_int{lambda != nullptr}, gated ? gated : w, cl_int{gated != nullptr}, gpad, w);
  launch2d(rt, k, Q, frames, 64, 1);
}

std::vector<float> offset_gate_cpu(unsigned Q, unsigned frames, const float* base, unsigned base_fs, unsigned base_cs,
                                   const float* bhat, unsigned bhat_fs, unsigned bhat_cs, float max_offset,
                                   const float* lambda, const float* gated, unsigned gpad) {
  std::vector<float> w(static_cast<size_t>(frames) * gpad, 0.f);
  for (unsigned f = 0; f < frames; ++f)
    for (unsigned i = 0; i < Q; ++i) {
      double d2 = 0;
      for (unsigned c = 0; c < 3; ++c) {
        const double d = double(base[f * base_fs + c * base_cs + i]) - bhat[f * bhat_fs + c * bhat_cs + i];
        d2 += d * d;
      }
      const bool exempt = gated && gated[i] == 0.f;
      w[f * gpad + i] = exempt || d2 <= double(max_offset) * max_offset ? (lambda ? lambda[f * gpad + i] : 1.f) : 0.f;
    }
  return w;
}

void to_interleaved(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned dst_off, cl_mem dst) {
  cl_kernel k = rt.kernel("model_compose", "skirt_model_to_interleaved");
  set_args(k, Q, frames, C, src.mem, src.fs, src.cs, dst_off, dst);
  launch2d(rt, k, Q, frames, 64, 1);
}

void to_network(Runtime& rt, unsigned Q, unsigned frames, unsigned C, Strided src, unsigned ld, unsigned row0,
                cl_mem dst, float log_floor) {
  cl_kernel k = rt.kernel("model_compose", "skirt_model_to_network");
  set_args(k, Q, frames, C, src.mem, src.fs, src.cs, ld, row0, dst, log_floor);
  launch2d(rt, k, Q, frames, 64, 1);
}

void compose_forward_cpu(const ComposeHost& h, std::vector<float>& x, std::vector<float>& n, std::vector<float>& disp,
                         std::vector<float>& e) {
  const size_t g = size_t(h.frames) * 3 * h.gpad;
  x.assign(g, 0.f), n.assign(g, 0.f), disp.assign(g, 0.f), e.assign(g, 0.f);
  for (unsigned f = 0; f < h.frames; ++f)
    for (unsigned i = 0; i < h.Q; ++i) {
      double T[12] = {0};
      for (unsigned k = 0; k < h.J; ++k)
        for (int q = 0; q < 12; ++q) T[q] += double(h.w[f * h.w_fs + k * h.w_cs + i]) * h.A[(f * h.J + k) * 12 + q];
      const unsigned j = f * h.Q + i;
      double u[3], len2 = 0;
      for (int a = 0; a < 3; ++a) {
        double p = T[4 * a + 3], d = 0, uu = 0;
        for (int c = 0; c < 3; ++c) {
          p += T[4 * a + c] * h.base[f * h.base_fs + c * h.base_cs + i];
          d += T[4 * a + c] * h.r[c * h.ld + j];
          uu += T[4 * a + c] * h.nh[c * h.ld + j];
        }
        const size_t o = (size_t(f) * 3 + a) * h.gpad + i;
        x[o] = float(p + h.scaling * d);
        disp[o] = float(h.scaling * d);
        u[a] = uu;
        len2 += uu * uu;
        if (h.reproj) {
          double q = T[4 * a + 3];
          for (int c = 0; c < 3; ++c) q += T[4 * a + c] * h.bhat[f * h.bhat_fs + c * h.bhat_cs + i];
          e[o] = float(q - h.b[f * h.b_fs + a * h.b_cs + i]);
        }
      }
      const double inv = 1.0 / std::sqrt(std::max(len2, 1e-20));
      for (int a = 0; a < 3; ++a) n[(size_t(f) * 3 + a) * h.gpad + i] = float(u[a] * inv);
    }
}

}  // namespace skirt::model
