// losses.cpp: host side of the device loss terms (kernels/geom_loss.cl, kernels/geom_reduce.cl).
#include "geometry/losses.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "geometry/loss_launch.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::geometry {

LossWorkspace::LossWorkspace(Runtime& rt, int slots) : slots_(slots) {
  require(slots > 0, ErrorCode::kInvalidArgument, "LossWorkspace: need at least one slot");
  scalars_ = Buffer(rt, static_cast<size_t>(slots) * sizeof(float));
  scalars_.fill(rt, 0.f);
  dummy_ = Buffer(rt, 16);
}

std::vector<float> LossWorkspace::read(Runtime& rt) const {
  std::vector<float> v(static_cast<size_t>(slots_));
  scalars_.read(rt, v.data(), v.size() * sizeof(float));
  return v;
}

Buffer& LossWorkspace::partial(Runtime& rt, size_t floats) {
  if (!partial_ || partial_.bytes() < floats * sizeof(float)) partial_ = Buffer(rt, floats * sizeof(float));
  return partial_;
}

namespace detail {

TermLaunch::TermLaunch(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& iterated, float comp_div,
                       Grad grad, const char* what)
    : rt_(rt), ws_(ws), out_(out), batch_(iterated), comp_div_(comp_div), grad_(grad.buf) {
  require(out.slot >= 0 && out.slot < ws.slots(), ErrorCode::kInvalidArgument,
          std::string(what) + ": slot " + std::to_string(out.slot) + " outside the workspace's " +
              std::to_string(ws.slots()) + " slots");
  require(!out.per_frame || out.per_frame->bytes() >= static_cast<size_t>(iterated.frames) * sizeof(float),
          ErrorCode::kInvalidSize, std::string(what) + ": the per-frame output needs one float per frame");
  groups_ = static_cast<unsigned>(div_up(static_cast<size_t>(iterated.pad), kLossWg));
  partial_ = &ws.partial(rt, static_cast<size_t>(groups_) * iterated.frames);
  // Gradient factor: 1/(all points * comp) for a batch mean; 1/(frames * comp) then / count_f per frame.
  if (out.reduction == Reduction::kMeanOverPoints) {
    gscale_ = grad.scale / (static_cast<float>(iterated.total_points()) * comp_div);
    gs_per_frame_ = 0;
  } else {
    gscale_ = grad.scale / (static_cast<float>(iterated.frames) * comp_div);
    gs_per_frame_ = 1;
  }
}

void TermLaunch::run(cl_kernel k) {
  launch2d(rt_, k, static_cast<size_t>(groups_) * kLossWg, batch_.frames, kLossWg, 1);
  cl_kernel r = rt_.kernel("geom_reduce", "skirt_geom_reduce");
  const int has_frame = out_.per_frame != nullptr;
  const Buffer& frame_out = has_frame ? *out_.per_frame : ws_.dummy();
  set_args(r, *partial_, static_cast<cl_uint>(groups_), static_cast<cl_uint>(batch_.frames), batch_.counts_dev,
           static_cast<cl_int>(0), static_cast<cl_float>(comp_div_),
           static_cast<cl_int>(out_.reduction == Reduction::kMeanOfFrameMeans ? 1 : 0), frame_out, has_frame,
           ws_.scalars(), static_cast<cl_uint>(out_.slot), LocalMem{kReduceWg * sizeof(float)});
  launch1d(rt_, r, kReduceWg, kReduceWg);
}

void check_per_point(const PointBatch& b, const Buffer* w, size_t elem_bytes, const char* what) {
  if (!w) return;
  require(w->bytes() >= static_cast<size_t>(b.frames) * b.pad * elem_bytes, ErrorCode::kInvalidSize,
          std::string(what) + ": a per-point array needs frames * pad = " +
              std::to_string(static_cast<size_t>(b.frames) * b.pad) + " entries");
}

}  // namespace detail

using detail::check_per_point;
using detail::kLossWg;
using detail::kReduceWg;
using detail::TermLaunch;

void loss_s2m(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& scan, const PointBatch& pred,
              const Buffer& nn_scan_to_pred, const Buffer* scan_weight, Grad grad_pred) {
  validate(scan, "loss_s2m: scan");
  validate(pred, "loss_s2m: pred");
  require_same_frames(scan, pred, false, "loss_s2m");
  check_per_point(scan, &nn_scan_to_pred, sizeof(int), "loss_s2m: nn_scan_to_pred");
  check_per_point(scan, scan_weight, sizeof(float), "loss_s2m: scan_weight");
  if (grad_pred.buf) validate_field(pred, *grad_pred.buf, 3, "loss_s2m: grad_pred");
  TermLaunch t(rt, ws, out, scan, 1.f, grad_pred, "loss_s2m");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_s2m");
  t.run(k, scan_weight, scan.xyz, scan.frame_stride(), scan.channel_stride(), scan.counts_dev,
        static_cast<cl_uint>(scan.pad), pred.xyz, pred.frame_stride(), pred.channel_stride(), pred.counts_dev,
        nn_scan_to_pred);
}

void loss_m2s_plane(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& pred, const PointBatch& scan,
                    const Buffer& scan_normals, const Buffer& nn_pred_to_scan, const Buffer* pred_weight,
                    Grad grad_pred) {
  validate(scan, "loss_m2s_plane: scan");
  validate(pred, "loss_m2s_plane: pred");
  require_same_frames(scan, pred, false, "loss_m2s_plane");
  validate_field(scan, scan_normals, 3, "loss_m2s_plane: scan_normals");
  check_per_point(pred, &nn_pred_to_scan, sizeof(int), "loss_m2s_plane: nn_pred_to_scan");
  check_per_point(pred, pred_weight, sizeof(float), "loss_m2s_plane: pred_weight");
  if (grad_pred.buf) validate_field(pred, *grad_pred.buf, 3, "loss_m2s_plane: grad_pred");
  TermLaunch t(rt, ws, out, pred, 1.f, grad_pred, "loss_m2s_plane");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_m2s_plane");
  t.run(k, pred_weight, pred.xyz, pred.frame_stride(), pred.channel_stride(), pred.counts_dev,
        static_cast<cl_uint>(pred.pad), scan.xyz, scan_normals, scan.frame_stride(), scan.channel_stride(),
        scan.counts_dev, nn_pred_to_scan);
}

void loss_normal_l1(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& pred,
                    const Buffer& pred_normals, const PointBatch& scan, const Buffer& scan_normals,
                    const Buffer& nn_pred_to_scan, const Buffer* pred_weight, Grad grad_normals) {
  validate(scan, "loss_normal_l1: scan");
  validate(pred, "loss_normal_l1: pred");
  require_same_frames(scan, pred, false, "loss_normal_l1");
  validate_field(pred, pred_normals, 3, "loss_normal_l1: pred_normals");
  validate_field(scan, scan_normals, 3, "loss_normal_l1: scan_normals");
  check_per_point(pred, &nn_pred_to_scan, sizeof(int), "loss_normal_l1: nn_pred_to_scan");
  check_per_point(pred, pred_weight, sizeof(float), "loss_normal_l1: pred_weight");
  if (grad_normals.buf) validate_field(pred, *grad_normals.buf, 3, "loss_normal_l1: grad_normals");
  TermLaunch t(rt, ws, out, pred, 3.f, grad_normals, "loss_normal_l1");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_normal_l1");
  t.run(k, pred_weight, pred_normals, pred.frame_stride(), pred.channel_stride(), pred.counts_dev,
        static_cast<cl_uint>(pred.pad), scan_normals, scan.frame_stride(), scan.channel_stride(), scan.counts_dev,
        nn_pred_to_scan);
}

void loss_mean_square(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& x,
                      int channels, bool per_component, const Buffer* weight, Grad grad_x) {
  validate(layout, "loss_mean_square: layout");
  require(channels > 0, ErrorCode::kInvalidArgument, "loss_mean_square: channels must be positive");
  validate_field(layout, x, channels, "loss_mean_square: x");
  check_per_point(layout, weight, sizeof(float), "loss_mean_square: weight");
  if (grad_x.buf) validate_field(layout, *grad_x.buf, channels, "loss_mean_square: grad_x");
  TermLaunch t(rt, ws, out, layout, per_component ? static_cast<float>(channels) : 1.f, grad_x, "loss_mean_square");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_sq");
  t.run(k, weight, x, layout.frame_stride(channels), layout.channel_stride(channels), static_cast<cl_int>(channels),
        layout.counts_dev, static_cast<cl_uint>(layout.pad), 2.f);
}

void loss_mean_norm_pow(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& x,
                        int channels, float p, const Buffer* weight, Grad grad_x) {
  validate(layout, "loss_mean_norm_pow: layout");
  require(channels > 0, ErrorCode::kInvalidArgument, "loss_mean_norm_pow: channels must be positive");
  require(p > 0.f && std::isfinite(p), ErrorCode::kInvalidArgument, "loss_mean_norm_pow: p must be positive");
  validate_field(layout, x, channels, "loss_mean_norm_pow: x");
  check_per_point(layout, weight, sizeof(float), "loss_mean_norm_pow: weight");
  if (grad_x.buf) validate_field(layout, *grad_x.buf, channels, "loss_mean_norm_pow: grad_x");
  TermLaunch t(rt, ws, out, layout, 1.f, grad_x, "loss_mean_norm_pow");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_sq");
  t.run(k, weight, x, layout.frame_stride(channels), layout.channel_stride(channels), static_cast<cl_int>(channels),
        layout.counts_dev, static_cast<cl_uint>(layout.pad), static_cast<cl_float>(p));
}

void loss_mean_abs(Runtime& rt, LossWorkspace& ws, const TermOut& out, const PointBatch& layout, const Buffer& a,
                   const Buffer& b, int channels, const Buffer* weight, Grad grad_a) {
  validate(layout, "loss_mean_abs: layout");
  require(channels > 0, ErrorCode::kInvalidArgument, "loss_mean_abs: channels must be positive");
  validate_field(layout, a, channels, "loss_mean_abs: a");
  validate_field(layout, b, channels, "loss_mean_abs: b");
  check_per_point(layout, weight, sizeof(float), "loss_mean_abs: weight");
  if (grad_a.buf) validate_field(layout, *grad_a.buf, channels, "loss_mean_abs: grad_a");
  TermLaunch t(rt, ws, out, layout, static_cast<float>(channels), grad_a, "loss_mean_abs");
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_l1");
  t.run(k, weight, a, b, layout.frame_stride(channels), layout.channel_stride(channels), static_cast<cl_int>(channels),
        layout.counts_dev, static_cast<cl_uint>(layout.pad));
}

void loss_latent_l2(Runtime& rt, LossWorkspace& ws, int slot, const Buffer& z, size_t n, Grad grad_z) {
  require(n > 0 && z.bytes() >= n * sizeof(float), ErrorCode::kInvalidSize,
          "loss_latent_l2: the code buffer holds fewer than n = " + std::to_string(n) + " floats");
  require(!grad_z.buf || grad_z.buf->bytes() >= n * sizeof(float), ErrorCode::kInvalidSize,
          "loss_latent_l2: the gradient buffer holds fewer than n floats");
  require(slot >= 0 && slot < ws.slots(), ErrorCode::kInvalidArgument, "loss_latent_l2: slot out of range");
  const size_t groups = div_up(n, kLossWg);
  Buffer& partial = ws.partial(rt, groups);
  cl_kernel k = rt.kernel("geom_loss", "skirt_geom_sq_flat");
  set_args(k, z, static_cast<cl_uint>(n), grad_z.buf ? *grad_z.buf : ws.dummy(),
           static_cast<cl_int>(grad_z.buf != nullptr), static_cast<cl_float>(grad_z.scale / static_cast<float>(n)),
           partial, LocalMem{kLossWg * sizeof(float)});
  launch2d(rt, k, groups * kLossWg, 1, kLossWg, 1);
  cl_kernel r = rt.kernel("geom_reduce", "skirt_geom_reduce");
  set_args(r, partial, static_cast<cl_uint>(groups), static_cast<cl_uint>(1), ws.dummy(), static_cast<cl_int>(n),
           static_cast<cl_float>(1.f), static_cast<cl_int>(0), ws.dummy(), static_cast<cl_int>(0), ws.scalars(),
           static_cast<cl_uint>(slot), LocalMem{kReduceWg * sizeof(float)});
  launch1d(rt, r, kReduceWg, kReduceWg);
}

}  // namespace skirt::geometry
