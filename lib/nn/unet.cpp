// unet.cpp: UNet (UnetNoCond7DS) assembly, forward and backward. Indexing: down conv i (0-based,
// conv1..conv7), up block j (0-based, 1..7); concat buffer j = [up block j output | skip of down i = 5 - j].
#include "nn/unet.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "nn/ops.hpp"

namespace skirt::nn {

namespace {
// A map whose frames follow each other (a whole tensor, not a channel range) is one point view of
// b*c rows: one launch instead of one per frame.
bool whole(const MapView& m) { return m.bs == m.c * m.hw(); }
PointView all_rows(const MapView& m) { return PointView{m.mem, m.off, m.b * m.c, m.hw(), m.hw()}; }
void map_act(Runtime& rt, const Activation& a, const MapView& x, const MapView& y) {
  if (whole(x) && whole(y)) return act_forward(rt, a, all_rows(x), all_rows(y));
  for (size_t b = 0; b < x.b; ++b) act_forward(rt, a, as_points(x, b), as_points(y, b));
}
void map_act_backward(Runtime& rt, const Activation& a, const MapView& x, const MapView& dy, const MapView& dx) {
  if (whole(x) && whole(dy) && whole(dx)) return act_backward(rt, a, all_rows(x), all_rows(dy), all_rows(dx));
  for (size_t b = 0; b < x.b; ++b) act_backward(rt, a, as_points(x, b), as_points(dy, b), as_points(dx, b));
}
const Activation kLeaky = Activation::leaky_relu(0.2f);
const Activation kRelu = Activation::relu();
}  // namespace

UNet::UNet(ParameterStore& store, const UNetConfig& cfg, const std::string& name) : cfg_(cfg) {
  require(cfg.size >= 128 && cfg.size % 128 == 0 && cfg.nf > 0 && cfg.in_channels > 0 && cfg.out_channels > 0,
          ErrorCode::kInvalidArgument, "UNetConfig: size must be a multiple of 128 (7 stride-2 levels), nf > 0");
  const size_t nf = cfg.nf;
  const size_t ch_down[7] = {nf, 2 * nf, 4 * nf, 8 * nf, 8 * nf, 8 * nf, 8 * nf};
  const size_t up_ch[7] = {8 * nf, 8 * nf, 8 * nf, 4 * nf, 2 * nf, nf, cfg.out_channels};
  std::copy(ch_down, ch_down + 7, ch_down_);
  std::copy(up_ch, up_ch + 7, up_ch_);
  for (int i = 0; i < 7; ++i) {
    size_t cin = i == 0 ? cfg.in_channels : ch_down[i - 1];
    down_.push_back(
        std::make_unique<Conv2d>(store, name + ".conv" + std::to_string(i + 1), cin, ch_down[i], 4, 2, 1, false));
    if (i >= 1 && i <= 5)
      down_bn_.push_back(std::make_unique<BatchNorm>(store, name + ".bn" + std::to_string(i + 1), ch_down[i], false));
  }
  for (int j = 0; j < 7; ++j) {
    // Input of up block j: d7 for j = 0, else concat buffer j - 1 = [up j-1 | skip of down 6 - j].
    size_t cin = j == 0 ? ch_down[6] : up_ch[j - 1] + ch_down[6 - j];
    std::string bn = name + ".upbn" + std::to_string(j + 1);
    if (j < 4)
      upconv_.push_back(std::make_unique<ConvTranspose2d>(store, name + ".upconv" + std::to_string(j + 1), cin,
                                                          up_ch[j], 4, 2, 1, false));
    else
      upc_.push_back(
          std::make_unique<Conv2d>(store, name + ".upconvC" + std::to_string(j + 1), cin, up_ch[j], 3, 1, 1, true));
    if (j < 6) up_bn_.push_back(std::make_unique<BatchNorm>(store, bn, up_ch[j], false));
  }
}

void UNet::resize(Runtime& rt, size_t batch) {
  if (batch == b_ && x_.buf) return;
  require(batch > 0, ErrorCode::kInvalidArgument, "UNet::resize: batch must be > 0");
  b_ = batch;
  const size_t S = cfg_.size;
  const size_t* ch_down = ch_down_;
  const size_t* up_ch = up_ch_;
  auto s = [S](int i) { return S >> i; };
  x_ = MapTensor(rt, batch, cfg_.in_channels, S, S);
  out_ = MapTensor(rt, batch, cfg_.out_channels, S, S);
  cdown_.clear();
  for (int i = 1; i <= 5; ++i) cdown_.emplace_back(rt, batch, ch_down[i], s(i + 1), s(i + 1));
  d7_ = MapTensor(rt, batch, ch_down[6], s(7), s(7));
  r7_ = MapTensor(rt, batch, ch_down[6], s(7), s(7));
  cat_.clear();
  relu_.clear();
  cup_.clear();
  for (int j = 0; j < 6; ++j) {
    cat_.emplace_back(rt, batch, up_ch[j] + ch_down[5 - j], s(6 - j), s(6 - j));
    relu_.emplace_back(rt, batch, up_ch[j] + ch_down[5 - j], s(6 - j), s(6 - j));
    cup_.emplace_back(rt, batch, up_ch[j], s(6 - j), s(6 - j));
  }
  ups_.clear();
  for (int j = 4; j < 7; ++j) ups_.emplace_back(rt, batch, cat_[j - 1].c, s(6 - j), s(6 - j));
  dcat_.clear();
  drelu_.clear();
  dups_.clear();
  dcup_.clear();
  dcdown_.clear();
  dd7_ = MapTensor();
  dr7_ = MapTensor();
}

MapView UNet::skip(int i) const { return cat_[5 - i].view().channels(up_ch_[5 - i], ch_down_[i]); }
MapView UNet::skip_grad(int i) const { return dcat_[5 - i].view().channels(up_ch_[5 - i], ch_down_[i]); }
long UNet::up_bias(int j) const { return j >= 4 && j < 6 ? upc_[j - 4]->bias_offset() : -1; }
MapView UNet::up(int j) const { return cat_[j].view().channels(0, up_ch_[j]); }
MapView UNet::up_grad(int j) const { return dcat_[j].view().channels(0, up_ch_[j]); }

void UNet::forward(Runtime& rt, bool training) {
  require(b_ > 0, ErrorCode::kInvalidArgument, "UNet::forward: call resize(batch) first");
  training_ = training;
  // Down path: conv1 -> LeakyReLU in place (the reference's in-place activation of the next block).
  down_[0]->forward(rt, x_.view(), skip(0));
  map_act(rt, kLeaky, skip(0), skip(0));
  for (int i = 1; i <= 5; ++i) {
    down_[i]->forward(rt, skip(i - 1), cdown_[i - 1].view());
    down_bn_[i - 1]->forward(rt, cdown_[i - 1].view(), skip(i), training, kLeaky);
  }
  down_[6]->forward(rt, skip(5), d7_.view());
  // Up path.
  map_act(rt, kRelu, d7_.view(), r7_.view());
  upconv_[0]->forward(rt, r7_.view(), cup_[0].view());
  up_bn_[0]->forward(rt, cup_[0].view(), up(0), training);
  for (int j = 1; j < 7; ++j) {
    map_act(rt, kRelu, cat_[j - 1].view(), relu_[j - 1].view());
    const MapView dst = j < 6 ? cup_[j].view() : out_.view();
    if (j < 4) {
      upconv_[j]->forward(rt, relu_[j - 1].view(), dst);
    } else {
      upsample2_forward(rt, relu_[j - 1].view(), ups_[j - 4].view());
      // Before a BN (j < 6) the conv's bias belongs to the BN (folded into its mean), not added here.
      upc_[j - 4]->forward(rt, ups_[j - 4].view(), dst, /*add_bias=*/j == 6);
    }
    if (j < 6) up_bn_[j]->forward(rt, cup_[j].view(), up(j), training, Activation::none(), up_bias(j));
  }
}

void UNet::backward(Runtime& rt, const MapView& d_output) {
  require(d_output.b == b_ && d_output.c == cfg_.out_channels && d_output.h == cfg_.size && d_output.w == cfg_.size,
          ErrorCode::kInvalidSize, "UNet::backward: d_output must match output()");
  if (dcat_.empty()) {
    for (int j = 0; j < 6; ++j) {
      dcat_.emplace_back(rt, b_, cat_[j].c, cat_[j].h, cat_[j].w);
      drelu_.emplace_back(rt, b_, cat_[j].c, cat_[j].h, cat_[j].w);
      dcup_.emplace_back(rt, b_, cup_[j].c, cup_[j].h, cup_[j].w);
    }
    for (auto& u : ups_) dups_.emplace_back(rt, b_, u.c, u.h, u.w);
    for (auto& c : cdown_) dcdown_.emplace_back(rt, b_, c.c, c.h, c.w);
    dd7_ = MapTensor(rt, b_, d7_.c, d7_.h, d7_.w);
    dr7_ = MapTensor(rt, b_, d7_.c, d7_.h, d7_.w);
  }
  const bool tr = training_;
  // Up path, last block first; each step ends with the gradient at concat buffer j - 1.
  for (int j = 6; j >= 1; --j) {
    MapView dsrc = d_output;
    if (j < 6) {
      up_bn_[j]->backward(rt, cup_[j].view(), up_grad(j), dcup_[j].view(), tr, Activation::none(), up_bias(j));
      dsrc = dcup_[j].view();
    }
    const MapView drelu = drelu_[j - 1].view();
    if (j < 4) {
      upconv_[j]->backward(rt, relu_[j - 1].view(), dsrc, &drelu);
    } else {
      const MapView dups = dups_[j - 4].view();
      upc_[j - 4]->backward(rt, ups_[j - 4].view(), dsrc, &dups, false, /*with_bias=*/j == 6);  // else the BN's
      upsample2_backward(rt, dups, drelu);
    }
    map_act_backward(rt, kRelu, relu_[j - 1].view(), drelu, dcat_[j - 1].view());
  }
  up_bn_[0]->backward(rt, cup_[0].view(), up_grad(0), dcup_[0].view(), tr);
  const MapView dr7 = dr7_.view();
  upconv_[0]->backward(rt, r7_.view(), dcup_[0].view(), &dr7);
  map_act_backward(rt, kRelu, r7_.view(), dr7, dd7_.view());
  // Down path: the gradient at each skip adds the next conv's data gradient to the up path's.
  MapView dskip5 = skip_grad(5);
  down_[6]->backward(rt, skip(5), dd7_.view(), &dskip5, /*accumulate_dx=*/true);
  for (int i = 5; i >= 1; --i) {
    down_bn_[i - 1]->backward(rt, cdown_[i - 1].view(), skip_grad(i), dcdown_[i - 1].view(), tr, kLeaky);
    MapView dprev = skip_grad(i - 1);
    down_[i]->backward(rt, skip(i - 1), dcdown_[i - 1].view(), &dprev, /*accumulate_dx=*/true);
  }
  map_act_backward(rt, kLeaky, skip(0), skip_grad(0), skip_grad(0));
  down_[0]->backward(rt, x_.view(), skip_grad(0), nullptr);
}

size_t UNet::flops() const {
  const size_t S = cfg_.size;
  size_t f = 0;
  for (int i = 0; i < 7; ++i) f += down_[i]->flops(b_, S >> (i + 1), S >> (i + 1));
  for (int j = 0; j < 4; ++j) f += upconv_[j]->flops(b_, S >> (7 - j), S >> (7 - j));
  for (int j = 4; j < 7; ++j) f += upc_[j - 4]->flops(b_, S >> (6 - j), S >> (6 - j));
  return f;
}

}  // namespace skirt::nn
