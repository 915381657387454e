// lbs_net.cpp: LbsNet assembly, forward and backward.
#include "nn/lbs_net.hpp"

#include "base/error.hpp"

namespace skirt::nn {

LbsNet::LbsNet(ParameterStore& store, const LbsNetConfig& cfg, const std::string& name)
    : cfg_(cfg),
      pe_rows_(pe_channels(cfg.uv_dims, cfg.pe_freqs)),
      in_pad_(pad_channels(pe_rows_ + cfg.code_channels)),
      act_(Activation::leaky_relu(cfg.slope)) {
  require(cfg.width % 16 == 0 && cfg.joints > 0 && cfg.uv_dims > 0, ErrorCode::kInvalidArgument,
          "LbsNetConfig: width must be a multiple of 16 and joints, uv_dims > 0");
  require(!cfg.pin || cfg.prior, ErrorCode::kInvalidArgument, "LbsNetConfig: pin needs a prior to pin to");
  const size_t w = cfg.width, in = pe_rows_ + cfg.code_channels;
  const LinearInit init = LinearInit::gaussian(cfg.init_sigma);
  l1_ = std::make_unique<Linear>(store, name + ".fc0", in_pad_, w, init,
                                 std::vector<std::pair<size_t, size_t>>{{in, in_pad_}});
  l2_ = std::make_unique<Linear>(store, name + ".fc1", w, w, init);
  l3_ = std::make_unique<Linear>(store, name + ".fc2", w + in_pad_, w, init,
                                 std::vector<std::pair<size_t, size_t>>{{w + in, w + in_pad_}});
  l4_ = std::make_unique<Linear>(store, name + ".fc3", w, cfg.joints, init);
}

void LbsNet::resize(Runtime& rt, size_t n) {
  if (n == n_ && cat_.buf) return;
  n_ = n;
  const size_t w = cfg_.width;
  uv_ = PointTensor(rt, cfg_.uv_dims, n);
  cat_ = PointTensor(rt, w + in_pad_, n);
  y1_ = PointTensor(rt, w, n);
  h1_ = PointTensor(rt, w, n);
  y2_ = PointTensor(rt, w, n);
  y3_ = PointTensor(rt, w, n);
  h3_ = PointTensor(rt, w, n);
  w_ = PointTensor(rt, cfg_.joints, n);
  if (cfg_.prior) prior_ = PointTensor(rt, cfg_.joints, n);
  if (cfg_.pin) freedom_ = PointTensor(rt, 1, n);
  dcat_ = PointTensor(rt, w + in_pad_, n);
  da_ = PointTensor(rt, w, n);
  db_ = PointTensor(rt, w, n);
  dlogit_ = PointTensor(rt, cfg_.joints, n);
}

PointView LbsNet::prior() const {
  require(cfg_.prior && prior_.buf, ErrorCode::kInvalidArgument, "LbsNet::prior: no prior (cfg.prior, resize first)");
  return prior_.view();
}

PointView LbsNet::freedom() const {
  require(cfg_.pin && freedom_.buf, ErrorCode::kInvalidArgument, "LbsNet::freedom: no pin (cfg.pin, resize first)");
  return freedom_.view();
}

void LbsNet::forward(Runtime& rt) {
  require(n_ > 0, ErrorCode::kInvalidArgument, "LbsNet::forward: call resize(n) first");
  const size_t w = cfg_.width;
  const PointView in = cat_.rows(w, in_pad_), h2 = cat_.rows(0, w);
  pe_forward(rt, uv_.view(), cat_.rows(w, pe_rows_), cfg_.pe_freqs, cfg_.pe_pi);
  l1_->forward(rt, in, y1_.view());
  act_forward(rt, act_, y1_.view(), h1_.view());
  l2_->forward(rt, h1_.view(), y2_.view());
  act_forward(rt, act_, y2_.view(), h2);
  l3_->forward(rt, cat_.view(), y3_.view());
  act_forward(rt, act_, y3_.view(), h3_.view());
  l4_->forward(rt, h3_.view(), dlogit_.view());  // logits, reused as scratch in backward
  if (cfg_.pin) scale_cols(rt, dlogit_.view(), freedom_.view());
  if (cfg_.prior) copy_rows(rt, prior_.view(), dlogit_.view(), /*accumulate=*/true);
  softmax_forward(rt, dlogit_.view(), w_.view());
}

void LbsNet::backward(Runtime& rt, const PointView& d_weights, bool input_grad) {
  require(d_weights.c == cfg_.joints && d_weights.n == n_ && d_weights.ld == cat_.ld, ErrorCode::kInvalidSize,
          "LbsNet::backward: d_weights must be [joints][ld]");
  const size_t w = cfg_.width;
  const PointView a = da_.view(), b = db_.view(), dcat = dcat_.view(), dlog = dlogit_.view();
  softmax_backward(rt, w_.view(), d_weights, dlog);
  if (cfg_.pin) scale_cols(rt, dlog, freedom_.view());
  l4_->backward(rt, h3_.view(), dlog, &a);
  act_backward(rt, act_, y3_.view(), a, a);
  l3_->backward(rt, cat_.view(), a, &dcat);
  act_backward(rt, act_, y2_.view(), dcat_.rows(0, w), b);
  l2_->backward(rt, h1_.view(), b, &a);
  act_backward(rt, act_, y1_.view(), a, a);
  const PointView din = dcat_.rows(w, in_pad_);
  l1_->backward(rt, cat_.rows(w, in_pad_), a, input_grad ? &din : nullptr, /*accumulate_dx=*/true);
}

}  // namespace skirt::nn
