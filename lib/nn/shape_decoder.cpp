// shape_decoder.cpp: ShapeDecoder assembly, forward and backward.
#include "nn/shape_decoder.hpp"

#include "base/error.hpp"
#include "nn/ops.hpp"

namespace skirt::nn {

ShapeDecoder::ShapeDecoder(ParameterStore& store, const ShapeDecoderConfig& cfg, const std::string& name)
    : cfg_(cfg),
      in_pad_(pad_channels(cfg.in_channels)),
      act_(Activation::softplus(cfg.softplus_beta, cfg.softplus_threshold)) {
  require(cfg.in_channels > 0 && cfg.width > 0 && cfg.width % 16 == 0 && cfg.out_channels > 0,
          ErrorCode::kInvalidArgument, "ShapeDecoderConfig: in_channels, out_channels > 0 and width a multiple of 16");
  const size_t w = cfg.width;
  const std::pair<size_t, size_t> in_pad_rows{cfg.in_channels, in_pad_};
  const char* names[9] = {"conv1", "conv2", "conv3", "conv4", "conv5", "conv6", "conv7", "conv6N", "conv7N"};
  const char* bn_names[9] = {"bn1", "bn2", "bn3", "bn4", "bn5", "bn6", "bn7", "bn6N", "bn7N"};
  hid_.resize(9);
  for (int i = 0; i < 9; ++i) {
    size_t in_rows = i == 0 ? in_pad_ : i == 4 ? in_pad_ + w : w;
    std::vector<std::pair<size_t, size_t>> pads;
    if (i == 0 || i == 4) pads.push_back(in_pad_rows);
    hid_[i].lin =
        std::make_unique<Linear>(store, name + "." + names[i], in_rows, w, LinearInit::pytorch_default(), pads);
    hid_[i].bn = std::make_unique<BatchNorm>(store, name + "." + bn_names[i], w, true);
  }
  out_lin_ = std::make_unique<Linear>(store, name + ".conv8", w, cfg.out_channels);
  out_lin_n_ = std::make_unique<Linear>(store, name + ".conv8N", w, cfg.out_channels);
}

void ShapeDecoder::resize(Runtime& rt, size_t n) {
  if (n == n_ && cat5_.buf) return;
  const size_t w = cfg_.width;
  n_ = n;
  cat5_ = PointTensor(rt, in_pad_ + w, n);
  for (size_t i = 0; i < hid_.size(); ++i) {
    hid_[i].y = PointTensor(rt, w, n);
    hid_[i].h = i == 3 ? PointTensor() : PointTensor(rt, w, n);  // h4 lives in cat5_
  }
  out_ = PointTensor(rt, cfg_.out_channels, n);
  out_n_ = PointTensor(rt, cfg_.out_channels, n);
  dcat5_ = PointTensor();
  dh5_ = PointTensor();
  scratch_a_ = PointTensor();
  scratch_b_ = PointTensor();
}

void ShapeDecoder::hidden_forward(Runtime& rt, Hidden& l, const PointView& x, const PointView& h, bool training) {
  l.lin->forward(rt, x, l.y.view(), /*add_bias=*/false);
  l.bn->forward(rt, l.y.view(), h, training, act_, static_cast<long>(l.lin->bias_offset()));
}

void ShapeDecoder::forward(Runtime& rt, bool training) {
  require(n_ > 0 && cat5_.buf, ErrorCode::kInvalidArgument, "ShapeDecoder::forward: call resize(n) first");
  training_ = training;
  const PointView h4 = cat5_.rows(in_pad_, cfg_.width);
  hidden_forward(rt, hid_[0], input(), hid_[0].h.view(), training);
  hidden_forward(rt, hid_[1], hid_[0].h.view(), hid_[1].h.view(), training);
  hidden_forward(rt, hid_[2], hid_[1].h.view(), hid_[2].h.view(), training);
  hidden_forward(rt, hid_[3], hid_[2].h.view(), h4, training);
  hidden_forward(rt, hid_[4], cat5_.view(), hid_[4].h.view(), training);
  const PointView h5 = hid_[4].h.view();
  // Coordinate head.
  hidden_forward(rt, hid_[5], h5, hid_[5].h.view(), training);
  hidden_forward(rt, hid_[6], hid_[5].h.view(), hid_[6].h.view(), training);
  out_lin_->forward(rt, hid_[6].h.view(), out_.view());
  // Normal head.
  hidden_forward(rt, hid_[7], h5, hid_[7].h.view(), training);
  hidden_forward(rt, hid_[8], hid_[7].h.view(), hid_[8].h.view(), training);
  out_lin_n_->forward(rt, hid_[8].h.view(), out_n_.view());
}

void ShapeDecoder::hidden_backward(Runtime& rt, Hidden& l, const PointView& x, const PointView& dh, const PointView& dy,
                                   const PointView* dx, bool accumulate_dx, bool training) {
  const long boff = static_cast<long>(l.lin->bias_offset());
  l.bn->backward(rt, l.y.view(), dh, dy, training, act_, boff);
  l.lin->backward(rt, x, dy, dx, accumulate_dx, /*with_bias=*/false);  // the BN owns the bias
}

void ShapeDecoder::backward(Runtime& rt, const PointView& d_coord, const PointView& d_normal, bool want_input_grad) {
  require(d_coord.c == cfg_.out_channels && d_normal.c == cfg_.out_channels && d_coord.n == n_ && d_normal.n == n_ &&
              d_coord.ld == cat5_.ld && d_normal.ld == cat5_.ld,
          ErrorCode::kInvalidSize, "ShapeDecoder::backward: output gradients must be [out][ld] for the resized n");
  const size_t w = cfg_.width;
  if (!dcat5_.buf) {
    dcat5_ = PointTensor(rt, in_pad_ + w, n_);
    dh5_ = PointTensor(rt, w, n_);
    scratch_a_ = PointTensor(rt, w, n_);
    scratch_b_ = PointTensor(rt, w, n_);
  }
  const bool tr = training_;
  const PointView a = scratch_a_.view(), b = scratch_b_.view(), dh5 = dh5_.view();
  const PointView h5 = hid_[4].h.view();
  // Coordinate head: conv8 -> (bn7, conv7) -> (bn6, conv6) -> dh5.
  out_lin_->backward(rt, hid_[6].h.view(), d_coord, &a);
  hidden_backward(rt, hid_[6], hid_[5].h.view(), a, a, &b, false, tr);
  hidden_backward(rt, hid_[5], h5, b, b, &dh5, false, tr);
  // Normal head, accumulating into dh5.
  out_lin_n_->backward(rt, hid_[8].h.view(), d_normal, &a);
  hidden_backward(rt, hid_[8], hid_[7].h.view(), a, a, &b, false, tr);
  hidden_backward(rt, hid_[7], h5, b, b, &dh5, true, tr);
  // Shared trunk: layer 5 reads cat([input, h4]); its dx fills both row blocks of dcat5.
  const PointView dcat = dcat5_.view();
  hidden_backward(rt, hid_[4], cat5_.view(), dh5, dh5, &dcat, false, tr);
  hidden_backward(rt, hid_[3], hid_[2].h.view(), dcat5_.rows(in_pad_, w), a, &b, false, tr);
  hidden_backward(rt, hid_[2], hid_[1].h.view(), b, b, &a, false, tr);
  hidden_backward(rt, hid_[1], hid_[0].h.view(), a, a, &b, false, tr);
  const PointView din = input_grad();
  hidden_backward(rt, hid_[0], input(), b, b, want_input_grad ? &din : nullptr, true, tr);
}

size_t ShapeDecoder::gemm_flops_per_point() const {
  size_t f = out_lin_->flops_per_point() + out_lin_n_->flops_per_point();
  for (const auto& l : hid_) f += l.lin->flops_per_point();
  return f;
}

}  // namespace skirt::nn
