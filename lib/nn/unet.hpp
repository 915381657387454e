// unet.hpp: the pose encoder UnetNoCond7DS of POP/SkiRT (method.md §2) with up_mode 'upconv' for the
// four inner up blocks and 'upsample' for the coordinate branch (the branch SkiRT uses):
//   down: conv1 (4x4 s2 p1, no bias); conv2..7 = LeakyReLU(0.2) -> conv 4x4 s2 p1 -> BN2d(affine=False)
//         (no BN on conv7); channels in -> nf -> 2nf -> 4nf -> 8nf x4.
//   up:   ReLU -> ConvTranspose 4x4 s2 p1 (no bias) -> BN -> cat(skip)  (blocks 1-4: 8nf, 8nf, 8nf, 4nf)
//         ReLU -> bilinear x2 -> Conv 3x3 p1 (bias) -> BN -> cat(skip)   (blocks 5, 6: 2nf, nf)
//         ReLU -> bilinear x2 -> Conv 3x3 p1 (bias) -> out channels     (block 7, no BN, no skip).
// The reference's LeakyReLU is in place, so the skip tensors it concatenates are LeakyReLU(d_i);
// this implementation reproduces that. Skips are zero-copy: each down block writes its output into
// the second half of the matching up block's concat buffer.
#pragma once

#include <memory>
#include <vector>

#include "nn/batchnorm.hpp"
#include "nn/conv.hpp"

namespace skirt::nn {

struct UNetConfig {
  size_t in_channels = 3, out_channels = 64, nf = 32;
  size_t size = 128;  // input height = width, divisible by 128
};

class UNet {
 public:
  UNet(ParameterStore& store, const UNetConfig& cfg, const std::string& name = "unet");
  void resize(Runtime& rt, size_t batch);
  MapView input() const { return x_.view(); }  // [B][in][S][S], fill before forward()
  void forward(Runtime& rt, bool training);
  MapView output() const { return out_.view(); }  // [B][out][S][S]
  // d_output -> parameter gradients (accumulated). No gradient to the input (posmaps are data).
  void backward(Runtime& rt, const MapView& d_output);
  // Forward FLOPs of all convolutions for the resized batch.
  size_t flops() const;
  size_t batch() const { return b_; }

 private:
  MapView skip(int i) const;  // skip part of concat buffer 5 - i (output of down conv i, i < 6)
  MapView skip_grad(int i) const;
  MapView up(int j) const;  // up part of concat buffer j
  MapView up_grad(int j) const;
  long up_bias(int j) const;  // the bias a BN of up block j folds in (its 3x3 conv's), -1 if none

  UNetConfig cfg_;
  size_t ch_down_[7], up_ch_[7];
  size_t b_ = 0;
  bool training_ = true;
  std::vector<std::unique_ptr<Conv2d>> down_;             // conv1..conv7
  std::vector<std::unique_ptr<BatchNorm>> down_bn_;       // bn for conv2..conv6 (index 0 = conv2)
  std::vector<std::unique_ptr<ConvTranspose2d>> upconv_;  // up blocks 1-4
  std::vector<std::unique_ptr<Conv2d>> upc_;              // 3x3 convs of up blocks 5-7
  std::vector<std::unique_ptr<BatchNorm>> up_bn_;         // bn of up blocks 1-6
  MapTensor x_, out_;
  std::vector<MapTensor> cdown_;  // conv outputs of conv2..conv6 (pre-BN), index i-2
  MapTensor d7_, r7_;             // conv7 output and its ReLU
  std::vector<MapTensor> cat_;    // concat buffers U1..U6: [up part | skip part]
  std::vector<MapTensor> relu_;   // ReLU(U1..U6)
  std::vector<MapTensor> cup_;    // pre-BN outputs of up blocks 1-6
  std::vector<MapTensor> ups_;    // upsampled maps feeding the 3x3 convs of blocks 5-7
  // Backward scratch.
  std::vector<MapTensor> dcat_, drelu_, dups_;
  std::vector<MapTensor> dcup_, dcdown_;
  MapTensor dd7_, dr7_;
};

}  // namespace skirt::nn
