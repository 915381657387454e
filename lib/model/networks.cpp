// networks.cpp: CoarseNet and FineNet: input assembly, forward and backward through the nn room.
#include "model/networks.hpp"

#include <algorithm>
#include <cmath>

#include "model/compose.hpp"
#include "model/regions.hpp"
#include "nn/adam.hpp"
#include "nn/ops.hpp"
#include "runtime/launch.hpp"
#include "runtime/phase_log.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

using nn::PointView;

void latent_l2_grad(Runtime& rt, nn::ParameterStore& store, size_t off, size_t n, float scale) {
  cl_kernel k = rt.kernel("model_compose", "skirt_model_l2_grad");
  set_args(k, store.params(), store.grads(), nn::u32(off), nn::u32(n), scale);
  launch1d(rt, k, n, 256);
}

void zero_rows(Runtime& rt, const PointView& v) {
  cl_kernel k = rt.kernel("util", "skirt_util_fill");
  const size_t count = v.c * v.ld;
  set_args(k, v.mem, nn::u32(v.off), nn::u32(count), 0.f);
  launch1d(rt, k, (count + 15) / 16, 64);  // 16 floats per work-item
}

// ---- CoarseNet ---------------------------------------------------------------------------------

CoarseNet::CoarseNet(const ModelConfig& cfg)
    : store_(static_cast<uint32_t>(cfg.seed) * 31u + 1u),
      code_dim_(cfg.coarse.code_dim),
      pe_freqs_(cfg.coarse.pe_freqs),
      pe_rows_(nn::pe_channels(3, cfg.coarse.pe_freqs)) {
  nn::ShapeDecoderConfig dc;
  dc.in_channels = pe_rows_ + 3 + code_dim_;
  dc.width = cfg.coarse.width;
  dec_ = std::make_unique<nn::ShapeDecoder>(store_, dc, "coarse_decoder");
  code_off_ = store_.add("z_coarse", code_dim_, nn::kGroupCodes);
  store_.init_normal(code_off_, code_dim_, 0.01f);
}

void CoarseNet::bind(Runtime& rt, const QueryData& q, int frames) {
  const size_t n = static_cast<size_t>(q.Q) * frames;
  dec_->resize(rt, n);
  const PointView in = dec_->input();
  tmp_ = nn::PointTensor(rt, 3, n);
  to_network(rt, q.Q, frames, 3, {q.d_tpos.mem(), 0, static_cast<unsigned>(q.Q)}, nn::u32(tmp_.ld), 0, tmp_.buf.mem());
  nn::pe_forward(rt, tmp_.view(), in.rows(0, pe_rows_), pe_freqs_, true);
  to_network(rt, q.Q, frames, 3, {q.d_tnrm.mem(), 0, static_cast<unsigned>(q.Q)}, nn::u32(in.ld),
             nn::u32(in.off / in.ld + pe_rows_), in.mem);
}

void CoarseNet::forward(Runtime& rt, bool training) {
  PhaseScope ph(rt, "decoder_fwd");
  const PointView code = dec_->input().rows(pe_rows_ + 3, code_dim_);
  zero_rows(rt, code);
  nn::bias_add(rt, code, store_.params(), code_off_);  // broadcast z_coarse to every point
  dec_->forward(rt, training);
}

void CoarseNet::backward(Runtime& rt, const PointView& dr, const PointView& dn) {
  PhaseScope ph(rt, "decoder_bwd");
  dec_->backward(rt, dr, dn, true);
  nn::bias_grad(rt, dec_->input_grad().rows(pe_rows_ + 3, code_dim_), store_.grads(), code_off_);
}

CoarseNet::CanonicalShape CoarseNet::canonical_shape(Runtime& rt, const QueryData& q, float transf_scaling,
                                                     bool normals, float near, float base_near, bool base_near_torso) {
  forward(rt, false);
  const auto r = nn::download(rt, coord());  // [3][Q]
  const size_t Q = static_cast<size_t>(q.Q);
  require(r.size() == 3 * Q && q.bhat.size() == 3 * Q, ErrorCode::kInternal,
          "CoarseNet::canonical_shape: bind q for one frame first");
  CanonicalShape s;
  s.points.resize(r.size());
  for (size_t i = 0; i < r.size(); ++i) s.points[i] = q.bhat[i] + transf_scaling * r[i];
  // fine.base_near: the points blended towards their body points as field.body_near blends the weights
  if (base_near > 0.f) {
    std::vector<float> keep;
    if (base_near_torso) {
      require(q.region.size() == Q, ErrorCode::kInternal, "CoarseNet::canonical_shape: queries without regions");
      keep.resize(Q);
      for (size_t i = 0; i < Q; ++i) keep[i] = q.region[i] == static_cast<unsigned char>(Region::kTorso) ? 1.f : 0.f;
    }
    body_near_blend(base_near, 3, q.Q, s.points.data(), q.bhat.data(), q.bhat.data(), s.points.data(),
                    keep.empty() ? nullptr : keep.data());
  }
  if (!normals) return s;
  auto& n = s.normals = nn::download(rt, normal());
  auto unit = [&](size_t i) {
    const double len =
        std::sqrt(double(n[i]) * n[i] + double(n[Q + i]) * n[Q + i] + double(n[2 * Q + i]) * n[2 * Q + i]);
    for (int c = 0; c < 3; ++c) {  // a degenerate vector falls back on the template normal
      float& v = n[c * Q + i];
      v = len > 1e-12 ? static_cast<float>(v / len) : q.tnrm[c * Q + i];
    }
  };
  for (size_t i = 0; i < Q; ++i) {
    unit(i);
    if (near <= 0.f) continue;
    // The coarse point's offset from its body point is transf_scaling * r.
    const double off = transf_scaling * std::sqrt(double(r[i]) * r[i] + double(r[Q + i]) * r[Q + i] +
                                                  double(r[2 * Q + i]) * r[2 * Q + i]);  // unfaded
    const double g = near_gate(off, near);
    if (g == 0) continue;
    for (int c = 0; c < 3; ++c) n[c * Q + i] = static_cast<float>(g * q.tnrm[c * Q + i] + (1 - g) * n[c * Q + i]);
    unit(i);
  }
  return s;
}

// ---- FineNet -----------------------------------------------------------------------------------

FineNet::FineNet(const ModelConfig& cfg, int joints)
    : cfg_(cfg),
      store_(static_cast<uint32_t>(cfg.seed) * 31u + 2u),
      pf_(cfg.fine.pose_feat),
      gf_(cfg.fine.geom_feat),
      G_(cfg.fine.geom_map_res) {
  nn::UNetConfig uc;
  uc.in_channels = 3;
  uc.out_channels = pf_;
  uc.nf = cfg.fine.unet_nf;
  uc.size = cfg.fine.posmap_res;
  unet_ = std::make_unique<nn::UNet>(store_, uc, "unet");
  nn::ShapeDecoderConfig dc;
  // fine.coarse_normal 2: the coarse normals after the template's (3 more input channels).
  dc.in_channels = pf_ + gf_ + 2 + 3 + (cfg.coarse_normal_input() && cfg.fine.coarse_normal == 2 ? 3 : 0);
  dc.width = cfg.fine.width;
  dec_ = std::make_unique<nn::ShapeDecoder>(store_, dc, "fine_decoder");
  if (cfg.predicts_weights()) {
    nn::LbsNetConfig lc;
    lc.code_channels = gf_;
    lc.width = cfg.fine.lbs_width;
    lc.joints = joints;
    lc.pe_freqs = cfg.fine.lbs_pe_freqs;
    lc.uv_dims = static_cast<size_t>(cfg.fine.lbs_input_dims());
    lc.prior = cfg.fine.lbs_prior > 0.f;
    lc.pin = cfg.pins_lbs();
    lbs_ = std::make_unique<nn::LbsNet>(store_, lc, "lbs_net");
  }
  z_count_ = gf_ * G_ * G_;
  z_off_ = store_.add("z_fine", z_count_, nn::kGroupCodes);
  store_.init_normal(z_off_, z_count_, 0.01f);
}

nn::MapView FineNet::z_map(cl_mem base) const { return {base, z_off_, 1, gf_, G_, G_, gf_ * G_ * G_}; }

void FineNet::bind(Runtime& rt, const QueryData& q, int frames, bool cache_geometry, const Buffer* w_prior,
                   const Buffer* freedom) {
  frames_ = frames;
  Q_ = q.Q;
  cache_ = cache_geometry;
  const size_t n = static_cast<size_t>(q.Q) * frames;
  unet_->resize(rt, frames);
  dec_->resize(rt, n);
  const PointView in = dec_->input();
  const unsigned row0 = nn::u32(in.off / in.ld);
  const unsigned Qu = static_cast<unsigned>(q.Q);
  to_network(rt, Qu, frames, 2, {q.d_uv.mem(), 0, Qu}, nn::u32(in.ld), row0 + nn::u32(pf_ + gf_), in.mem);
  to_network(rt, Qu, frames, 3, {q.d_tnrm.mem(), 0, Qu}, nn::u32(in.ld), row0 + nn::u32(pf_ + gf_ + 2), in.mem);
  std::vector<int> per_frame(frames), shared(frames, 0);
  for (int f = 0; f < frames; ++f) per_frame[f] = f;
  std::vector<float> uv(2 * n);  // the query UVs of every frame, as the decoder input holds them
  for (size_t r = 0; r < 2; ++r)
    for (int f = 0; f < frames; ++f) std::copy_n(q.uv.begin() + r * q.Q, q.Q, uv.begin() + r * n + size_t(f) * q.Q);
  pose_sampler_ = std::make_unique<nn::GridSampler>(rt, per_frame, q.Q, uv);
  geom_sampler_ = std::make_unique<nn::GridSampler>(rt, shared, q.Q, uv);
  d_unet_ = nn::MapTensor(rt, frames, pf_, cfg_.fine.posmap_res, cfg_.fine.posmap_res);
  if (lbs_) {
    lbs_->resize(rt, n);
    const Buffer& src = cfg_.fine.lbs_body_point ? q.d_bhat : q.d_uv;  // [dims][Q], the same for every frame
    to_network(rt, Qu, frames, nn::u32(cfg_.fine.lbs_input_dims()), {src.mem(), 0, Qu}, nn::u32(lbs_->uv().ld), 0,
               lbs_->uv().mem);
    if (w_prior) set_lbs_prior(rt, *w_prior, freedom);
  }
  require(!cache_ || !needs_lbs_prior() || w_prior, ErrorCode::kInvalidArgument,
          "FineNet::bind: this LBS network needs its prior weights");
  if (cache_) {
    sample_geometry(rt);
    if (lbs_) {
      lbs_->forward(rt);
      w_cache_ = nn::PointTensor(rt, lbs_->weights().c, n);
      nn::copy_rows(rt, lbs_->weights(), w_cache_.view());
    }
  }
}

void FineNet::set_query_normals(Runtime& rt, const Buffer& normals) {
  const unsigned Qu = static_cast<unsigned>(Q_);
  require(cfg_.coarse_normal_input(), ErrorCode::kInvalidArgument,
          "FineNet::set_query_normals: this config's decoder reads the template normals (fine.coarse_normal 0)");
  require(Q_ > 0 && normals.bytes() >= 3 * size_t(Qu) * sizeof(float), ErrorCode::kInvalidSize,
          "FineNet::set_query_normals: the normals must be [3][queries] of the bound query set");
  const PointView in = dec_->input();
  const unsigned row = nn::u32(pf_ + gf_ + 2) + (cfg_.fine.coarse_normal == 2 ? 3u : 0u);  // 1: replaces the template's
  to_network(rt, Qu, nn::u32(frames_), 3, {normals.mem(), 0, Qu}, nn::u32(in.ld), nn::u32(in.off / in.ld) + row,
             in.mem);
}

void FineNet::set_lbs_prior(Runtime& rt, const Buffer& w_prior, const Buffer* freedom) {
  if (!needs_lbs_prior()) return;
  const unsigned J = nn::u32(lbs_->prior().c), Qu = static_cast<unsigned>(Q_);
  require(w_prior.bytes() >= size_t(J) * Qu * sizeof(float), ErrorCode::kInvalidSize,
          "FineNet::set_lbs_prior: the prior weights must be [joints][queries]");
  // The floor keeps a joint the prior rules out reachable.
  to_network(rt, Qu, nn::u32(frames_), J, {w_prior.mem(), 0, Qu}, nn::u32(lbs_->prior().ld), 0, lbs_->prior().mem,
             cfg_.fine.lbs_prior);
  if (!needs_lbs_freedom()) return;
  require(freedom && freedom->bytes() >= size_t(Qu) * sizeof(float), ErrorCode::kInvalidArgument,
          "FineNet::set_lbs_prior: fine.lbs_pin needs the points' freedom [queries]");
  const nn::PointView m = lbs_->freedom();
  to_network(rt, Qu, nn::u32(frames_), 1, {freedom->mem(), 0, Qu}, nn::u32(m.ld), nn::u32(m.off / m.ld), m.mem);
}

void FineNet::sample_geometry(Runtime& rt) {
  const PointView in = dec_->input();
  geom_sampler_->forward(rt, z_map(store_.params()), in.rows(pf_, gf_));
  if (lbs_) nn::copy_rows(rt, in.rows(pf_, gf_), lbs_->code());
}

void FineNet::forward(Runtime& rt, bool training) {
  const PointView in = dec_->input();
  {
    PhaseScope ph(rt, "unet_fwd");
    unet_->forward(rt, training);
  }
  {
    PhaseScope ph(rt, "sample_fwd");
    pose_sampler_->forward(rt, unet_->output(), in.rows(0, pf_));
    if (!cache_) sample_geometry(rt);
  }
  if (!cache_ && lbs_) {
    PhaseScope ph(rt, "lbs_fwd");
    lbs_->forward(rt);
  }
  PhaseScope ph(rt, "decoder_fwd");
  dec_->forward(rt, training);
}

void FineNet::backward(Runtime& rt, const PointView& dr, const PointView& dn, const PointView* dw) {
  require(!cache_, ErrorCode::kInvalidArgument, "FineNet::backward after an inference bind (cache_geometry)");
  const nn::MapView dz = z_map(store_.grads());
  if (lbs_ && dw) {
    PhaseScope ph(rt, "lbs_bwd");
    lbs_->backward(rt, *dw, /*input_grad=*/cfg_.fine.lbs_code_grad != 0);
  }
  {
    PhaseScope ph(rt, "decoder_bwd");
    dec_->backward(rt, dr, dn, true);
  }
  {
    PhaseScope ph(rt, "sample_bwd");
    const PointView gin = dec_->input_grad();
    // Both consumers of the geometry feature (decoder, LBS network) add their gradients first, so the
    // gather into z_fine (all frames on one map) runs once.
    if (lbs_ && dw && cfg_.fine.lbs_code_grad)
      nn::copy_rows(rt, lbs_->code_grad(), gin.rows(pf_, gf_), /*accumulate=*/true);
    geom_sampler_->backward(rt, dz, gin.rows(pf_, gf_));
    if (codes_only_) return;
    d_unet_.buf.fill(rt, 0.f);
    pose_sampler_->backward(rt, d_unet_.view(), gin.rows(0, pf_));
  }
  PhaseScope ph(rt, "unet_bwd");
  unet_->backward(rt, d_unet_.view());
}

double FineNet::warmup_lbs(Runtime& rt, const Buffer& target, int steps, float lr) {
  require(lbs_ && !cache_, ErrorCode::kInvalidArgument, "warmup_lbs needs a training bind with an LBS network");
  const size_t n = static_cast<size_t>(Q_) * frames_;
  const size_t J = lbs_->weights().c;
  nn::PointTensor t(rt, J, n), dw(rt, J, n);
  to_network(rt, Q_, frames_, nn::u32(J), {target.mem(), 0, static_cast<unsigned>(Q_)}, nn::u32(t.ld), 0, t.buf.mem());
  nn::AdamOptions ao;
  ao.lr = {{nn::kGroupNetwork, lr}, {nn::kGroupCodes, 0.f}};
  nn::Adam adam(rt, store_, ao);
  cl_kernel k = rt.kernel("model_compose", "skirt_model_mse_grad");
  sample_geometry(rt);
  for (int s = 0; s < steps; ++s) {
    lbs_->forward(rt);
    set_args(k, lbs_->weights().mem, t.buf.mem(), dw.buf.mem(), nn::u32(n), nn::u32(t.ld), nn::u32(J),
             2.f / float(n * J));
    launch1d(rt, k, n, 64);
    lbs_->backward(rt, dw.view(), /*input_grad=*/false);  // the codes are not trained here
    adam.step(rt, /*zero_grads=*/true);
    // CLBlast allocates temporaries per transposed GEMM, freed only when the call completes: without a
    // sync the host runs hundreds of steps ahead and holds all of them (gigabytes).
    if (s % 8 == 7) rt.finish();
  }
  lbs_->forward(rt);
  const auto w = nn::download(rt, lbs_->weights()), tv = nn::download(rt, t.view());
  double se = 0;
  for (size_t i = 0; i < w.size(); ++i) se += double(w[i] - tv[i]) * (w[i] - tv[i]);
  return std::sqrt(se / double(w.size()));
}

}  // namespace skirt::model
