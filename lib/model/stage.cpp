// stage.cpp: batch loading, forward/compose, the loss terms with their weights and schedules, and
// the backward chain of a Stage.
#include "model/stage.hpp"

#include <cmath>
#include <optional>

#include "geometry/adaptive_weights.hpp"
#include "model/regions.hpp"
#include "nn/adam.hpp"
#include "runtime/phase_log.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

namespace {
Buffer zeros(Runtime& rt, size_t floats) {
  Buffer b(rt, std::max<size_t>(floats, 1) * sizeof(float));
  b.fill(rt, 0.f);
  return b;
}
}  // namespace

StageInputs coarse_stage_inputs(const QueryData& coarse_queries, int frames) {
  StageInputs in;
  in.queries = &coarse_queries;
  in.frames = frames;
  in.base = &coarse_queries.d_bhat;
  in.w_fixed = &coarse_queries.d_w_body;
  in.is_coarse = true;
  return in;
}

StageInputs fine_stage_inputs(const ModelConfig& cfg, const QueryData& fine_queries, int frames, const Buffer& base,
                              const Buffer* w_field) {
  StageInputs in;
  in.queries = &fine_queries;
  in.frames = frames;
  in.base = &base;
  in.w_fixed = cfg.lbs_weights == LbsWeights::kBody    ? &fine_queries.d_w_body
               : cfg.lbs_weights == LbsWeights::kField ? w_field
                                                       : nullptr;
  in.w_target = w_field;
  return in;
}

namespace {
const StageInputs& checked(const StageInputs& in, const StageNetwork* net) {
  require(in.queries && in.base && net, ErrorCode::kInvalidArgument, "Stage: queries, base points or network missing");
  return in;
}
}  // namespace

Stage::Stage(Runtime& rt, const ModelConfig& cfg, const Subject& s, std::unique_ptr<StageNetwork> net,
             const StageInputs& in)
    : cfg_(cfg),
      subject_(s),
      queries_(*checked(in, net.get()).queries),
      frames_(in.frames),
      net_(std::move(net)),
      base_(*in.base),
      w_fixed_(in.w_fixed),
      w_target_(in.w_target),
      is_coarse_(in.is_coarse),
      joints_(s.joints()) {
  const bool predicted = net_->predicts_weights();
  require(predicted || w_fixed_, ErrorCode::kInvalidArgument, "Stage: fixed weights missing");
  reproj_ = predicted && cfg.loss.reproj > 0;
  lbs_loss_ = predicted && w_target_ && cfg.loss.lbs > 0;
  const int Q = queries_.Q, frames = frames_;
  const int gpad = static_cast<int>(round_up(static_cast<size_t>(Q), geometry::kPointPad));
  transforms_ = zeros(rt, static_cast<size_t>(frames) * joints_ * kAffineFloats);
  posed_body_ = zeros(rt, static_cast<size_t>(frames) * 3 * Q);
  pred_ = geometry::PointBatch::allocate(rt, std::vector<int>(frames, Q), geometry::BatchLayout::kFrameMajor, gpad);
  const size_t g3 = pred_.field_floats(3), gJ = pred_.field_floats(joints_);
  pred_normals_ = zeros(rt, g3), displacement_ = zeros(rt, g3), residual_ = zeros(rt, g3), w_geo_ = zeros(rt, gJ);
  grad_points_ = zeros(rt, g3), grad_normals_ = zeros(rt, g3), grad_displacement_ = zeros(rt, g3);
  grad_residual_ = zeros(rt, g3), grad_w_geo_ = zeros(rt, gJ);
  const size_t n = static_cast<size_t>(Q) * frames;
  grad_coord_ = nn::PointTensor(rt, 3, n), grad_normal_ = nn::PointTensor(rt, 3, n);
  if (predicted) grad_weights_ = nn::PointTensor(rt, joints_, n);
  if (lbs_loss_) w_target_geo_ = zeros(rt, gJ);
  refresh_lbs_target(rt);
  loss_ws_ = std::make_unique<geometry::LossWorkspace>(rt, kNumSlots);
  if (cfg.loss.rgl_off_legs != 1.f) {  // constant per query: built once
    std::vector<float> w(static_cast<size_t>(frames) * gpad, 0.f);
    for (int f = 0; f < frames; ++f)
      for (int i = 0; i < Q; ++i) {
        const bool scaled = !queries_.on_leg[i] && (!cfg.loss.rgl_off_legs_torso ||
                                                    queries_.region[i] == static_cast<unsigned char>(Region::kTorso));
        w[size_t(f) * gpad + i] = scaled ? cfg.loss.rgl_off_legs : 1.f;
      }
    rgl_weight_ = Buffer::from(rt, w);
  }
}

void Stage::refresh_lbs_target(Runtime& rt) {
  if (!lbs_loss_) return;
  const int Q = queries_.Q;
  to_geometry(rt, Q, frames_, joints_, {w_target_->mem(), 0, static_cast<unsigned>(Q)}, static_cast<int>(pred_.pad),
              w_target_geo_.mem());
}

void Stage::load(Runtime& rt, const FrameStore& st, const std::vector<int>& idx) {
  require(static_cast<int>(idx.size()) == frames_, ErrorCode::kInvalidSize, "Stage::load: wrong batch size");
  PhaseScope ph(rt, "load");
  const size_t Q = queries_.Q, RR = static_cast<size_t>(subject_.posmap_res()) * subject_.posmap_res();
  const Buffer& b_all = is_coarse_ ? st.posed.b_coarse : st.posed.b_fine;
  const Buffer& bhat_all = is_coarse_ ? st.posed.bhat_coarse : st.posed.bhat_fine;
  per_frame_bhat_ = reproj_ && static_cast<bool>(bhat_all);
  if (per_frame_bhat_ && !frame_bhat_) frame_bhat_ = zeros(rt, static_cast<size_t>(frames_) * 3 * Q);
  if (!scan_.frames || scan_.pad != st.spad) {
    std::vector<int> counts(frames_, st.spad);
    scan_ = geometry::PointBatch::allocate(rt, counts, geometry::BatchLayout::kFrameMajor, st.spad);
    scan_normals_ = zeros(rt, scan_.field_floats(3));
  }
  // One gather launch per field for the whole batch (batch_idx_dev_ shared by them).
  if (!batch_idx_dev_) batch_idx_dev_ = Buffer(rt, static_cast<size_t>(frames_) * sizeof(int));
  batch_idx_upload_.write(rt, batch_idx_dev_, idx.data(), idx.size() * sizeof(int));
  const size_t J12 = static_cast<size_t>(joints_) * kAffineFloats, Q3 = 3 * Q, S3 = 3 * static_cast<size_t>(st.spad);
  gather_blocks(rt, st.posed.A, transforms_, {0, J12, 0, J12, J12}, idx, batch_idx_dev_);
  gather_blocks(rt, b_all, posed_body_, {0, Q3, 0, Q3, Q3}, idx, batch_idx_dev_);
  if (per_frame_bhat_) gather_blocks(rt, bhat_all, frame_bhat_, {0, Q3, 0, Q3, Q3}, idx, batch_idx_dev_);
  gather_blocks(rt, st.scans, scan_.xyz, {0, S3, 0, S3, S3}, idx, batch_idx_dev_);
  gather_blocks(rt, st.scan_normals, scan_normals_, {0, S3, 0, S3, S3}, idx, batch_idx_dev_);
  if (net_->has_unet_input()) {
    const nn::MapView in = net_->unet_input();
    gather_blocks(rt, st.posed.posmaps, in.mem, {0, 3 * RR, in.off, in.bs, 3 * RR}, idx, batch_idx_dev_);
  }
  for (int f = 0; f < frames_; ++f) scan_.counts[f] = st.counts[static_cast<size_t>(idx[f])];
  scan_counts_upload_.write(rt, scan_.counts_dev, scan_.counts.data(), scan_.counts.size() * sizeof(int));
}

void Stage::load_poses(Runtime& rt, const PosedFrames& posed, int first, int count) {
  require(count >= 1 && count <= frames_, ErrorCode::kInvalidSize, "Stage::load_poses: wrong batch size");
  const size_t RR = static_cast<size_t>(subject_.posmap_res()) * subject_.posmap_res();
  const size_t frame_transform_bytes = static_cast<size_t>(joints_) * kAffineFloats * sizeof(float);
  copy_device(rt, posed.A.mem(), first * frame_transform_bytes, transforms_.mem(), 0, count * frame_transform_bytes);
  if (net_->has_unet_input()) {
    const nn::MapView in = net_->unet_input();
    for (int f = 0; f < count; ++f)
      copy_device(rt, posed.posmaps.mem(), (first + f) * 3 * RR * sizeof(float), in.mem,
                  (in.off + f * in.bs) * sizeof(float), 3 * RR * sizeof(float));
  }
}

ComposeArgs Stage::compose_args() const {
  ComposeArgs a;
  a.Q = static_cast<unsigned>(queries_.Q);
  a.frames = static_cast<unsigned>(frames_);
  a.J = static_cast<unsigned>(joints_);
  a.scaling = cfg_.transf_scaling;
  a.A = transforms_.mem();
  const nn::PointView r = net_->coord(), nh = net_->normal();
  a.r = r.mem, a.nh = nh.mem;
  a.ld = nn::u32(r.ld);
  if (net_->predicts_weights()) {
    const nn::PointView w = net_->weights();
    a.w = {w.mem, a.Q, nn::u32(w.ld)};
  } else {
    a.w = {w_fixed_->mem(), 0, a.Q};
  }
  a.base = {base_.mem(), 0, a.Q};
  a.reproj = reproj_;
  a.bhat = per_frame_bhat_ ? Strided{frame_bhat_.mem(), 3 * a.Q, a.Q} : Strided{queries_.d_bhat.mem(), 0, a.Q};
  a.b = {posed_body_.mem(), 3 * a.Q, a.Q};
  a.gpad = static_cast<unsigned>(pred_.pad);
  return a;
}

void Stage::forward(Runtime& rt, bool training) {
  net_->forward(training);
  PhaseScope ph(rt, "compose_fwd");
  compose_forward(rt, compose_args(), pred_.xyz.mem(), pred_normals_.mem(), displacement_.mem(), residual_.mem(),
                  lbs_loss_ ? w_geo_.mem() : nullptr);
}

StepLosses Stage::losses_and_backward(Runtime& rt, int epoch) {
  using namespace geometry;
  const auto& L = cfg_.loss;
  // With pose blend shapes the shared b-hat lacks them and T'(w_body)[b-hat; 1] != b (method.md §1).
  require(!reproj_ || per_frame_bhat_ || !has_pose_blend_shapes(subject_.body()), ErrorCode::kInvalidArgument,
          "Stage: L_reproj on a body with pose blend shapes needs a frame store made with_bhat");
  std::optional<PhaseScope> ph;
  ph.emplace(rt, "knn");
  grid_scan_.build(rt, scan_);
  grid_pred_.build(rt, pred_);
  grid_pred_.nearest(rt, scan_, scan_nn_idx_, scan_nn_d2_);
  grid_scan_.nearest(rt, pred_, pred_nn_idx_, pred_nn_d2_);

  // Point-adaptive weights (binary or smooth) from the kNN radii of the predictions, after a warm-up.
  const bool adapt = cfg_.adaptive != AdaptiveMode::kOff && epoch > L.adaptive_start_epoch;
  if (adapt)
    point_adaptive_weights(
        rt, *loss_ws_, grid_adapt_, pred_,
        cfg_.adaptive == AdaptiveMode::kBinary ? geometry::AdaptiveMode::kBinary : geometry::AdaptiveMode::kSmooth,
        radius_, lambda_, adapt_frame_stats_, kAdaptMean, kAdaptVar);
  auto lam = [&](const char* term) -> const Buffer* { return adapt && cfg_.adaptive_on(term) ? &lambda_ : nullptr; };
  ph.reset();
  ph.emplace(rt, "losses");
  for (Buffer* g : {&grad_points_, &grad_normals_, &grad_displacement_, &grad_residual_, &grad_w_geo_})
    g->fill(rt, 0.f);

  // The normal term is off (x1e-6) before normal_start_epoch, as the reference's schedule.
  const float w_normal = epoch < L.normal_start_epoch ? L.normal * 1e-6f : L.normal;
  loss_s2m(rt, *loss_ws_, {kS2m}, scan_, pred_, scan_nn_idx_, nullptr, {&grad_points_, L.s2m});
  loss_m2s_plane(rt, *loss_ws_, {kM2s}, pred_, scan_, scan_normals_, pred_nn_idx_, nullptr, {&grad_points_, L.m2s});
  loss_normal_l1(rt, *loss_ws_, {kNormal}, pred_, pred_normals_, scan_, scan_normals_, pred_nn_idx_, nullptr,
                 {&grad_normals_, w_normal});
  const Buffer* w_rgl = rgl_weight_ ? &rgl_weight_ : lam("rgl");  // the config refuses both at once
  loss_mean_square(rt, *loss_ws_, {kRgl}, pred_, displacement_, 3, true, w_rgl, {&grad_displacement_, L.rgl});
  if (lbs_loss_)
    loss_mean_abs(rt, *loss_ws_, {kLbs}, pred_, w_geo_, w_target_geo_, joints_, lam("lbs"), {&grad_w_geo_, L.lbs});
  if (reproj_) {
    const Buffer* w_reproj = lam("reproj");
    if (L.reproj_offset > 0.f) {  // only where the coarse shape lies close to the body
      const ComposeArgs a = compose_args();
      ensure_bytes(rt, reproj_gate_, static_cast<size_t>(frames_) * pred_.pad * sizeof(float));
      // loss.reproj_offset_legs: only the leg queries are gated
      offset_gate(rt, a.Q, a.frames, a.base, a.bhat, L.reproj_offset, w_reproj ? w_reproj->mem() : nullptr,
                  L.reproj_offset_legs ? queries_.d_on_leg.mem() : nullptr, a.gpad, reproj_gate_.mem());
      w_reproj = &reproj_gate_;
    }
    // p = 2 is the released code's squared norm (the same kernel path as loss_mean_square's)
    loss_mean_norm_pow(rt, *loss_ws_, {kReproj}, pred_, residual_, 3, L.reproj_power, w_reproj,
                       {&grad_residual_, L.reproj});
  }

  const bool want_dw = net_->predicts_weights();
  ph.reset();
  ph.emplace(rt, "compose_bwd");
  compose_backward(rt, compose_args(), grad_points_.mem(), grad_normals_.mem(), grad_displacement_.mem(),
                   reproj_ ? grad_residual_.mem() : nullptr, lbs_loss_ ? grad_w_geo_.mem() : nullptr,
                   grad_coord_.buf.mem(), grad_normal_.buf.mem(), want_dw ? grad_weights_.buf.mem() : nullptr);
  ph.reset();
  const nn::PointView dwv = want_dw ? grad_weights_.view() : nn::PointView{};
  net_->backward(grad_coord_.view(), grad_normal_.view(), want_dw ? &dwv : nullptr);

  ph.emplace(rt, "losses");
  const auto v = loss_ws_->read(rt);  // the step's one host sync
  ph.reset();
  StepLosses out;
  out.terms["s2m"] = v[kS2m];
  out.terms["m2s"] = v[kM2s];
  out.terms["normal"] = v[kNormal];
  out.terms["rgl"] = v[kRgl];
  if (lbs_loss_) out.terms["lbs"] = v[kLbs];
  if (reproj_) out.terms["reproj"] = v[kReproj];
  out.total = L.s2m * v[kS2m] + L.m2s * v[kM2s] + w_normal * v[kNormal] + L.rgl * v[kRgl] +
              (lbs_loss_ ? L.lbs * v[kLbs] : 0.0) + (reproj_ ? L.reproj * v[kReproj] : 0.0);
  return out;
}

nn::AdamOptions adam_options(const ModelConfig& cfg) {
  nn::AdamOptions ao;
  ao.lr = {{nn::kGroupNetwork, cfg.lr_network}, {nn::kGroupCodes, cfg.lr_codes}};
  return ao;
}

StepLosses train_step(Runtime& rt, Stage& stage, const FrameStore& st, const std::vector<int>& idx, int epoch,
                      nn::Adam& adam, nn::ParameterStore& store, size_t code_off, size_t code_n, float latent) {
  stage.load(rt, st, idx);
  stage.forward(rt, true);
  const StepLosses l = stage.losses_and_backward(rt, epoch);
  PhaseScope ph(rt, "adam");
  if (code_n) latent_l2_grad(rt, store, code_off, code_n, 2.f * latent / code_n);
  adam.step(rt, /*zero_grads=*/true);
  return l;
}

}  // namespace skirt::model
