// fit.cpp: fitting a new outfit's codes to one scan with frozen networks.
#include "model/fit.hpp"

#include <cmath>

#include "model/networks.hpp"
#include "model/outfits.hpp"
#include "model/stage.hpp"
#include "model/subject.hpp"
#include "nn/adam.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

namespace {

// Adam steps on the code range only: inference-mode forward (BN running statistics, frozen), the
// training losses' backward, the latent L2, Adam with the network group's rate 0. Returns the losses
// of the first and last step.
std::pair<double, double> optimise_code(Runtime& rt, Stage& stage, const FrameStore& st, nn::ParameterStore& store,
                                        size_t off, size_t n, int epoch, const ModelConfig& cfg, const FitOptions& o,
                                        const std::string& name, int steps) {
  nn::AdamOptions ao = adam_options(cfg);
  ao.lr[nn::kGroupNetwork] = 0.f;
  ao.lr[nn::kGroupCodes] = o.lr;
  nn::Adam adam(rt, store, ao);
  stage.load(rt, st, {0});
  std::pair<double, double> first_last{0, 0};
  for (int s = 0; s < steps; ++s) {
    stage.forward(rt, false);
    const StepLosses l = stage.losses_and_backward(rt, epoch);
    if (!std::isfinite(l.total))
      fail(ErrorCode::kInvalidValue, "fitting the " + name + " code: the loss became NaN/Inf at step " +
                                         std::to_string(s) + " (learning rate too high?)");
    latent_l2_grad(rt, store, off, n, 2.f * cfg.loss.latent / n);
    adam.step(rt, /*zero_grads=*/true);
    if (s == 0) first_last.first = l.total;
    first_last.second = l.total;
    if (o.progress) {
      FitProgress p;
      p.stage = name, p.step = s, p.steps = steps, p.loss = l.total;
      if (!o.progress(p))
        fail(ErrorCode::kCancelled, "fitting cancelled in the " + name + " stage, step " + std::to_string(s));
    }
  }
  return first_last;
}

std::vector<float> with_code(std::vector<float> params, size_t off, const std::vector<float>& code) {
  std::copy(code.begin(), code.end(), params.begin() + off);
  return params;
}

}  // namespace

void ensure_outfit_list(Avatar& a, int joints) {
  if (!a.outfits.empty()) return;
  CodeLayout l;
  const FineNet fn(a.config, joints);
  l.fine_off = fn.code_offset(), l.fine_n = fn.code_size();
  if (!a.coarse_params.empty()) {
    const CoarseNet cn(a.config);
    l.coarse_off = cn.code_offset(), l.coarse_n = cn.code_size();
  }
  require(l.fine_off + l.fine_n <= a.params.size() &&
              (l.coarse_n == 0 || l.coarse_off + l.coarse_n <= a.coarse_params.size()),
          ErrorCode::kFormat, "the avatar's network sizes do not match its config: the file is damaged");
  Outfit o;
  o.name = outfit_names(a).front();
  o.z_fine.assign(a.params.begin() + l.fine_off, a.params.begin() + l.fine_off + l.fine_n);
  if (l.coarse_n)
    o.z_coarse.assign(a.coarse_params.begin() + l.coarse_off, a.coarse_params.begin() + l.coarse_off + l.coarse_n);
  o.coarse_points = a.coarse_points;
  o.w_field = a.w_field;
  a.outfits = {o};
  a.outfit = 0;
  a.code_layout = l;
}

FitResult fit_outfit(Runtime& rt, Avatar& av, const body::BodyModel& body, const CaptureFrame& frame,
                     const FitOptions& o) {
  check_outfit_name(o.name, "the new outfit's name");
  for (const auto& n : outfit_names(av))
    if (n == o.name)
      fail(ErrorCode::kInvalidArgument, "the avatar already has an outfit named '" + o.name + "': pick another name");
  require(o.coarse_steps >= 0 && o.coarse_steps <= 100000 && o.fine_steps >= 0 && o.fine_steps <= 100000,
          ErrorCode::kInvalidArgument, "fit steps must be in [0, 100000]");
  require(std::isfinite(o.lr) && o.lr > 0 && o.lr <= 1, ErrorCode::kInvalidArgument,
          "the fit's learning rate must be in (0, 1]");
  const ModelConfig& cfg = av.config;
  Capture cap;
  cap.body = body;
  if (av.body_spec.contains("betas")) cap.betas = av.body_spec.at("betas").get<std::vector<float>>();
  cap.frames = {frame};
  validate_capture(cap, "the scan to fit");
  const Subject subject(rt, body, cap.betas, cfg);
  require(subject.fine().set.face == av.query_face, ErrorCode::kInvalidArgument,
          "the body model does not match the avatar (its UV query set differs): pass the body it was trained on");
  const int J = subject.joints();
  Avatar a = av;  // the avatar changes only when everything worked
  ensure_outfit_list(a, J);
  const QueryData& qc = subject.coarse();
  const QueryData& qf = subject.fine();
  const bool reproj = cfg.predicts_weights() && cfg.loss.reproj > 0;
  const FrameStore st =
      make_frame_store(rt, subject, cap.frames, cfg.scan_points, cfg.seed, cfg.needs_coarse(), reproj);
  FitResult res;
  Outfit out;
  out.name = o.name;
  Buffer normals;  // fine.coarse_normal: the decoder's normal input, the new outfit's coarse normals

  if (cfg.needs_coarse()) {
    require(!a.coarse_params.empty(), ErrorCode::kUnsupported,
            "this avatar file predates the stored coarse network: re-train it to fit new outfits");
    CoarseNet cn(cfg);
    cn.allocate(rt);
    require(a.coarse_params.size() == cn.store().n_params() && a.coarse_state.size() == cn.store().n_state(),
            ErrorCode::kFormat, "the avatar's coarse network does not match its config: the file is damaged");
    const size_t off = cn.code_offset(), n = cn.code_size();
    cn.store().set(rt, with_code(a.coarse_params, off, random_code(n, o.seed * 2 + 1)));
    cn.store().set_state(rt, a.coarse_state);
    cn.bind(rt, qc, 1);
    Stage stage(rt, cfg, subject, std::make_unique<CoarseStageNetwork>(rt, cn), coarse_stage_inputs(qc, 1));
    std::tie(res.coarse_first, res.coarse_last) =
        optimise_code(rt, stage, st, cn.store(), off, n, cfg.coarse.epochs - 1, cfg, o, "coarse", o.coarse_steps);
    const auto p = cn.store().get(rt);
    out.z_coarse.assign(p.begin() + off, p.begin() + off + n);
    cn.bind(rt, qf, 1);
    auto shape = cn.canonical_shape(rt, qf, cfg.transf_scaling, cfg.coarse_normal_input(), cfg.coarse_normal_near(),
                                    cfg.fine.base_near, cfg.fine.base_near_torso != 0);
    out.coarse_points = std::move(shape.points);
    if (cfg.coarse_normal_input()) normals = Buffer::from(rt, shape.normals);
  }
  Buffer base = out.coarse_points.empty() ? Buffer::from(rt, qf.bhat) : Buffer::from(rt, out.coarse_points);
  const bool need_field = cfg.needs_field();
  Buffer w_field, freedom;  // freedom: fine.lbs_pin's, at the fitted outfit's base points
  if (need_field) {
    const field::LbsField fld = build_field(rt, body, cfg);
    query_field(rt, fld, cfg, qf, base, w_field, cfg.pins_lbs() ? &freedom : nullptr);
    out.w_field = w_field.to_vector(rt);
  }

  FineNet fn(cfg, J);
  fn.allocate(rt);
  require(a.params.size() == fn.store().n_params() && a.state.size() == fn.store().n_state(), ErrorCode::kFormat,
          "the avatar's network sizes do not match its config: the file is damaged");
  const size_t off = fn.code_offset(), n = fn.code_size();
  fn.store().set(rt, with_code(a.params, off, random_code(n, o.seed * 2 + 2)));
  fn.store().set_state(rt, a.state);
  fn.bind(rt, qf, 1, /*cache_geometry=*/false, need_field ? &w_field : nullptr, freedom ? &freedom : nullptr);
  if (normals) fn.set_query_normals(rt, normals);
  fn.set_codes_only(true);  // frozen networks: the UNet's backward would only feed rate-0 weights
  Stage stage(rt, cfg, subject, std::make_unique<FineStageNetwork>(rt, fn),
              fine_stage_inputs(cfg, qf, 1, base, need_field ? &w_field : nullptr));
  std::tie(res.fine_first, res.fine_last) =
      optimise_code(rt, stage, st, fn.store(), off, n, cfg.fine.epochs - 1, cfg, o, "fine", o.fine_steps);
  const auto p = fn.store().get(rt);
  out.z_fine.assign(p.begin() + off, p.begin() + off + n);
  add_outfit(a, std::move(out));
  a.meta["fitted"][o.name] = {{"frame", frame.name},
                              {"coarse_steps", o.coarse_steps},
                              {"fine_steps", o.fine_steps},
                              {"lr", o.lr},
                              {"loss", {res.coarse_first, res.coarse_last, res.fine_first, res.fine_last}}};
  av = std::move(a);
  return res;
}

}  // namespace skirt::model
