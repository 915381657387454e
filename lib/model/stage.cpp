// stage.cpp: batch loading, forward/compose, the loss terms with their weights and schedules, and
// the backward chain of a Stage.
#include "model/stage.hpp"

#include <cmath>
#include <optional>

#include "geometry/adaptive_weights.hpp"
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

Stage::Stage(Runtime& rt, const ModelConfig& cfg, const Subject& s, const QueryData& q, int frames, StageNet net,
             const Buffer& base, const Buffer* w_fixed, const Buffer* w_target, bool is_coarse)
    : cfg_(cfg),
      s_(s),
      q_(q),
      frames_(frames),
      net_(std::move(net)),
      base_(base),
      w_fixed_(w_fixed),
      w_target_(w_target),
      coarse_(is_coarse),
      J_(s.joints()) {
  const bool predicted = static_cast<bool>(net_.weights);
  require(predicted || w_fixed_, ErrorCode::kInvalidArgument, "Stage: fixed weights missing");
  reproj_ = predicted && cfg.loss.reproj > 0;
  lbs_loss_ = predicted && w_target_ && cfg.loss.lbs > 0;
  const int Q = q.Q;
  const int gpad = static_cast<int>(round_up(static_cast<size_t>(Q), geometry::kPointPad));
  A_ = zeros(rt, static_cast<size_t>(frames) * J_ * 12);
  b_ = zeros(rt, static_cast<size_t>(frames) * 3 * Q);
  pred_ = geometry::PointBatch::allocate(rt, std::vector<int>(frames, Q), geometry::BatchLayout::kFrameMajor, gpad);
  const size_t g3 = pred_.field_floats(3), gJ = pred_.field_floats(J_);
  n_ = zeros(rt, g3), disp_ = zeros(rt, g3), e_ = zeros(rt, g3), w_geo_ = zeros(rt, gJ);
  dx_ = zeros(rt, g3), dn_ = zeros(rt, g3), ddisp_ = zeros(rt, g3), de_ = zeros(rt, g3), dw_geo_ = zeros(rt, gJ);
  const size_t n = static_cast<size_t>(Q) * frames;
  dr_ = nn::PointTensor(rt, 3, n), dnh_ = nn::PointTensor(rt, 3, n);
  if (predicted) dw_ = nn::PointTensor(rt, J_, n);
  if (lbs_loss_) w_target_geo_ = zeros(rt, gJ);
  refresh_lbs_target(rt);
  ws_ = std::make_unique<geometry::LossWorkspace>(rt, kNumSlots);
}

void Stage::refresh_lbs_target(Runtime& rt) {
  if (!lbs_loss_) return;
  const int Q = q_.Q;
  to_geometry(rt, Q, frames_, J_, {w_target_->mem(), 0, static_cast<unsigned>(Q)}, static_cast<int>(pred_.pad),
              w_target_geo_.mem());
}

void Stage::load(Runtime& rt, const FrameStore& st, const std::vector<int>& idx) {
  require(static_cast<int>(idx.size()) == frames_, ErrorCode::kInvalidSize, "Stage::load: wrong batch size");
  PhaseScope ph(rt, "load");
  const size_t Q = q_.Q, RR = static_cast<size_t>(s_.posmap_res()) * s_.posmap_res();
  const Buffer& b_all = coarse_ ? st.posed.b_coarse : st.posed.b_fine;
  const Buffer& bhat_all = coarse_ ? st.posed.bhat_coarse : st.posed.bhat_fine;
  frame_bhat_ = reproj_ && static_cast<bool>(bhat_all);
  if (frame_bhat_ && !bhat_) bhat_ = zeros(rt, static_cast<size_t>(frames_) * 3 * Q);
  if (!scan_.frames || scan_.pad != st.spad) {
    std::vector<int> counts(frames_, st.spad);
    scan_ = geometry::PointBatch::allocate(rt, counts, geometry::BatchLayout::kFrameMajor, st.spad);
    scan_n_ = zeros(rt, scan_.field_floats(3));
  }
  // One gather launch per field for the whole batch (idx_dev_ shared by them).
  if (!idx_dev_) idx_dev_ = Buffer(rt, static_cast<size_t>(frames_) * sizeof(int));
  idx_dev_.write(rt, idx.data(), idx.size() * sizeof(int));
  const size_t J12 = static_cast<size_t>(J_) * 12, Q3 = 3 * Q, S3 = 3 * static_cast<size_t>(st.spad);
  gather_blocks(rt, st.posed.A, A_, {0, J12, 0, J12, J12}, idx, idx_dev_);
  gather_blocks(rt, b_all, b_, {0, Q3, 0, Q3, Q3}, idx, idx_dev_);
  if (frame_bhat_) gather_blocks(rt, bhat_all, bhat_, {0, Q3, 0, Q3, Q3}, idx, idx_dev_);
  gather_blocks(rt, st.scans, scan_.xyz, {0, S3, 0, S3, S3}, idx, idx_dev_);
  gather_blocks(rt, st.scan_normals, scan_n_, {0, S3, 0, S3, S3}, idx, idx_dev_);
  if (net_.unet_input) {
    const nn::MapView in = net_.unet_input();
    gather_blocks(rt, st.posed.posmaps, in.mem, {0, 3 * RR, in.off, in.bs, 3 * RR}, idx, idx_dev_);
  }
  for (int f = 0; f < frames_; ++f) scan_.counts[f] = st.counts[static_cast<size_t>(idx[f])];
  scan_.counts_dev.write(rt, scan_.counts.data(), scan_.counts.size() * sizeof(int));
}

void Stage::load_poses(Runtime& rt, const PosedFrames& posed, int first, int count) {
  require(count >= 1 && count <= frames_, ErrorCode::kInvalidSize, "Stage::load_poses: wrong batch size");
  const size_t RR = static_cast<size_t>(s_.posmap_res()) * s_.posmap_res();
  copy_device(rt, posed.A.mem(), static_cast<size_t>(first) * J_ * 48, A_.mem(), 0,
              static_cast<size_t>(count) * J_ * 48);
  if (net_.unet_input) {
    const nn::MapView in = net_.unet_input();
    for (int f = 0; f < count; ++f)
      copy_device(rt, posed.posmaps.mem(), (first + f) * 3 * RR * 4, in.mem, (in.off + f * in.bs) * 4, 3 * RR * 4);
  }
}

ComposeArgs Stage::compose_args() const {
  ComposeArgs a;
  a.Q = static_cast<unsigned>(q_.Q);
  a.frames = static_cast<unsigned>(frames_);
  a.J = static_cast<unsigned>(J_);
  a.scaling = cfg_.transf_scaling;
  a.A = A_.mem();
  const nn::PointView r = net_.coord(), nh = net_.normal();
  a.r = r.mem, a.nh = nh.mem;
  a.ld = nn::u32(r.ld);
  if (net_.weights) {
    const nn::PointView w = net_.weights();
    a.w = {w.mem, a.Q, nn::u32(w.ld)};
  } else {
    a.w = {w_fixed_->mem(), 0, a.Q};
  }
  a.base = {base_.mem(), 0, a.Q};
  a.reproj = reproj_;
  a.bhat = frame_bhat_ ? Strided{bhat_.mem(), 3 * a.Q, a.Q} : Strided{q_.d_bhat.mem(), 0, a.Q};
  a.b = {b_.mem(), 3 * a.Q, a.Q};
  a.gpad = static_cast<unsigned>(pred_.pad);
  return a;
}

void Stage::forward(Runtime& rt, bool training) {
  net_.forward(training);
  PhaseScope ph(rt, "compose_fwd");
  compose_forward(rt, compose_args(), pred_.xyz.mem(), n_.mem(), disp_.mem(), e_.mem(),
                  lbs_loss_ ? w_geo_.mem() : nullptr);
}

StepLosses Stage::losses_and_backward(Runtime& rt, int epoch) {
  using namespace geometry;
  const auto& L = cfg_.loss;
  // With pose blend shapes the shared b-hat lacks them and T'(w_body)[b-hat; 1] != b (method.md §1).
  require(!reproj_ || frame_bhat_ || !has_pose_blend_shapes(s_.body()), ErrorCode::kInvalidArgument,
          "Stage: L_reproj on a body with pose blend shapes needs a frame store made with_bhat");
  std::optional<PhaseScope> ph;
  ph.emplace(rt, "knn");
  grid_scan_.build(rt, scan_);
  grid_pred_.build(rt, pred_);
  grid_pred_.nearest(rt, scan_, idx_s2p_, d2_s2p_);
  grid_scan_.nearest(rt, pred_, idx_p2s_, d2_p2s_);

  // Point-adaptive weights (binary or smooth) from the kNN radii of the predictions, after a warm-up.
  const bool adapt = cfg_.adaptive != AdaptiveMode::kOff && epoch > L.adaptive_start_epoch;
  if (adapt)
    point_adaptive_weights(
        rt, *ws_, grid_adapt_, pred_,
        cfg_.adaptive == AdaptiveMode::kBinary ? geometry::AdaptiveMode::kBinary : geometry::AdaptiveMode::kSmooth,
        radius_, lambda_, adapt_frame_stats_, kAdaptMean, kAdaptVar);
  auto lam = [&](const char* term) -> const Buffer* { return adapt && cfg_.adaptive_on(term) ? &lambda_ : nullptr; };
  ph.reset();
  ph.emplace(rt, "losses");
  for (Buffer* g : {&dx_, &dn_, &ddisp_, &de_, &dw_geo_}) g->fill(rt, 0.f);

  // The normal term is off (x1e-6) before normal_start_epoch, as the reference's schedule.
  const float w_normal = epoch < L.normal_start_epoch ? L.normal * 1e-6f : L.normal;
  loss_s2m(rt, *ws_, {kS2m}, scan_, pred_, idx_s2p_, nullptr, {&dx_, L.s2m});
  loss_m2s_plane(rt, *ws_, {kM2s}, pred_, scan_, scan_n_, idx_p2s_, nullptr, {&dx_, L.m2s});
  loss_normal_l1(rt, *ws_, {kNormal}, pred_, n_, scan_, scan_n_, idx_p2s_, nullptr, {&dn_, w_normal});
  loss_mean_square(rt, *ws_, {kRgl}, pred_, disp_, 3, true, lam("rgl"), {&ddisp_, L.rgl});
  if (lbs_loss_) loss_mean_abs(rt, *ws_, {kLbs}, pred_, w_geo_, w_target_geo_, J_, lam("lbs"), {&dw_geo_, L.lbs});
  if (reproj_) loss_mean_square(rt, *ws_, {kReproj}, pred_, e_, 3, false, lam("reproj"), {&de_, L.reproj});

  const bool want_dw = static_cast<bool>(net_.weights);
  ph.reset();
  ph.emplace(rt, "compose_bwd");
  compose_backward(rt, compose_args(), dx_.mem(), dn_.mem(), ddisp_.mem(), reproj_ ? de_.mem() : nullptr,
                   lbs_loss_ ? dw_geo_.mem() : nullptr, dr_.buf.mem(), dnh_.buf.mem(),
                   want_dw ? dw_.buf.mem() : nullptr);
  ph.reset();
  const nn::PointView dwv = want_dw ? dw_.view() : nn::PointView{};
  net_.backward(dr_.view(), dnh_.view(), want_dw ? &dwv : nullptr);

  ph.emplace(rt, "losses");
  const auto v = ws_->read(rt);  // the step's one host sync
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

StageNet coarse_stage_net(Runtime& rt, CoarseNet& n) {
  StageNet s;
  s.forward = [&rt, &n](bool training) { n.forward(rt, training); };
  s.backward = [&rt, &n](const nn::PointView& dr, const nn::PointView& dn, const nn::PointView*) {
    n.backward(rt, dr, dn);
  };
  s.coord = [&n] { return n.coord(); };
  s.normal = [&n] { return n.normal(); };
  s.ld = n.ld();
  return s;
}

StageNet fine_stage_net(Runtime& rt, FineNet& n) {
  StageNet s;
  s.forward = [&rt, &n](bool training) { n.forward(rt, training); };
  s.backward = [&rt, &n](const nn::PointView& dr, const nn::PointView& dn, const nn::PointView* dw) {
    n.backward(rt, dr, dn, dw);
  };
  s.coord = [&n] { return n.coord(); };
  s.normal = [&n] { return n.normal(); };
  if (n.has_lbs()) s.weights = [&n] { return n.weights(); };
  s.unet_input = [&n] { return n.unet_input(); };
  s.ld = n.ld();
  return s;
}

}  // namespace skirt::model
