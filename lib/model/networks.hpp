// networks.hpp: the two SkiRT stages as networks over bound query sets.
//   CoarseNet: decoder input = NeRF-PE(template xyz, with pi) | template normal | the outfit's global
//              code z_coarse (broadcast) -> residual r and normal (method.md §2, "SkiRT_Coarse").
//   FineNet:   UNet pose encoder over the posed body's UV posmap, the auto-decoded UV feature map
//              z_fine, both sampled bilinearly at the query UVs; decoder input = pose feature |
//              geometry feature | query UV | template normal -> residual and normal; the LBS
//              network (PE(UV) | geometry feature -> softmax over joints) when weights are predicted.
// Both keep their parameters, gradients and BN statistics in one ParameterStore each (codes in the
// kGroupCodes Adam group). bind() fixes the query set and the number of frames of the next passes.
#pragma once

#include <memory>
#include <vector>

#include "model/config.hpp"
#include "model/subject.hpp"
#include "nn/grid_sample.hpp"
#include "nn/lbs_net.hpp"
#include "nn/params.hpp"
#include "nn/shape_decoder.hpp"
#include "nn/tensor.hpp"
#include "nn/unet.hpp"

namespace skirt::model {

// Adds scale * z to the gradient of the code range [off, off + n) of a store (latent L2 of weight
// w: scale = 2 w / n for w * mean(z^2)).
void latent_l2_grad(Runtime& rt, nn::ParameterStore& store, size_t off, size_t n, float scale);
// Zero-fills rows of a network-layout view (all ld columns).
void zero_rows(Runtime& rt, const nn::PointView& v);

class CoarseNet {
 public:
  explicit CoarseNet(const ModelConfig& cfg);
  void allocate(Runtime& rt) { store_.allocate(rt); }
  void bind(Runtime& rt, const QueryData& q, int frames);
  void forward(Runtime& rt, bool training);
  nn::PointView coord() const { return dec_->coord(); }
  nn::PointView normal() const { return dec_->normal(); }
  void backward(Runtime& rt, const nn::PointView& dr, const nn::PointView& dn);
  // The coarse shape in the canonical pose, of the code now in the store, at the query set q this network
  // is bound to for one frame: the points x = b-hat + transf_scaling * r [3][Q] (the fine stage's base
  // points) and, when asked, the unit normals [3][Q] (the normal head's output before any posing: the fine
  // decoder's normal input under fine.coarse_normal). near > 0 blends the normals towards the template
  // normal where the coarse point lies near its body point (near_gate of the offset; fine.coarse_normal 3).
  // One forward pass serves both.
  struct CanonicalShape {
    std::vector<float> points, normals;  // normals empty unless asked for
  };
  // base_near > 0 (fine.base_near): the points blended towards their body points by body_near_blend
  // (the body point within base_near, the coarse one beyond twice it); the normals' gate reads the unfaded
  // offset. base_near_torso (fine.base_near_torso): only the torso's queries (QueryData::region) are blended.
  CanonicalShape canonical_shape(Runtime& rt, const QueryData& q, float transf_scaling, bool normals, float near = 0.f,
                                 float base_near = 0.f, bool base_near_torso = false);
  nn::ParameterStore& store() { return store_; }
  const nn::ParameterStore& store() const { return store_; }
  size_t code_offset() const { return code_off_; }
  size_t code_size() const { return code_dim_; }
  size_t decoder_flops_per_point() const { return dec_->gemm_flops_per_point(); }

 private:
  nn::ParameterStore store_;
  std::unique_ptr<nn::ShapeDecoder> dec_;
  size_t code_dim_, code_off_, pe_freqs_, pe_rows_;
  nn::PointTensor tmp_;
};

class FineNet {
 public:
  FineNet(const ModelConfig& cfg, int joints);
  void allocate(Runtime& rt) { store_.allocate(rt); }
  // Binds the query set for `frames` frames per pass. cache_geometry: sample z_fine (and run the LBS
  // network) once here, for inference, instead of in every forward.
  // w_prior, freedom: as set_lbs_prior's (an inference bind must get them here).
  void bind(Runtime& rt, const QueryData& q, int frames, bool cache_geometry = false, const Buffer* w_prior = nullptr,
            const Buffer* freedom = nullptr);
  nn::MapView unet_input() const { return unet_->input(); }
  // Replaces the decoder's normal input ([3][Q], the template normals bind() writes) by other unit
  // normals for every bound frame: the coarse shape's (fine.coarse_normal). Call after each bind().
  void set_query_normals(Runtime& rt, const Buffer& normals);
  void forward(Runtime& rt, bool training);
  nn::PointView coord() const { return dec_->coord(); }
  nn::PointView normal() const { return dec_->normal(); }
  bool has_lbs() const { return static_cast<bool>(lbs_); }
  nn::PointView weights() const { return cache_ ? w_cache_.view() : lbs_->weights(); }  // [J][ld]
  // dw may be null (weights not predicted or not trained).
  void backward(Runtime& rt, const nn::PointView& dr, const nn::PointView& dn, const nn::PointView* dw);
  // Fitting a code with the networks frozen: backward stops at the geometry code (no pose-feature
  // gradient and no UNet backward, whose gradients reach only frozen weights).
  void set_codes_only(bool on) { codes_only_ = on; }
  // Warm-up of the LBS network towards target weights [J][Q] (the pre-diffused field at the base
  // points): `steps` Adam steps on the mean squared error, LBS layers only. Returns the final RMSE.
  double warmup_lbs(Runtime& rt, const Buffer& target, int steps, float lr);
  // Whether the LBS network adds a prior to its logits (fine.lbs_prior > 0), and the prior's weights
  // [J][Q] at the bound queries (the field at the base points), repeated for every frame. Call after
  // bind() and again when the weights change (another outfit); an inference bind must get it in bind().
  // With fine.lbs_pin (needs_lbs_freedom) also the points' freedom [Q] (lbs_freedom), else ignored.
  bool needs_lbs_prior() const { return lbs_ && cfg_.fine.lbs_prior > 0.f; }
  bool needs_lbs_freedom() const { return lbs_ && cfg_.pins_lbs(); }
  void set_lbs_prior(Runtime& rt, const Buffer& w_prior, const Buffer* freedom = nullptr);
  nn::ParameterStore& store() { return store_; }
  const nn::ParameterStore& store() const { return store_; }
  size_t code_offset() const { return z_off_; }
  size_t code_size() const { return z_count_; }
  int frames() const { return frames_; }
  // Forward FLOPs of the bound batch (UNet) and per point (decoder, LBS network), for benchmarks.
  size_t unet_flops() const { return unet_->flops(); }
  size_t decoder_flops_per_point() const { return dec_->gemm_flops_per_point(); }
  size_t lbs_flops_per_point() const { return lbs_ ? lbs_->gemm_flops_per_point() : 0; }

 private:
  nn::MapView z_map(cl_mem base) const;
  void sample_geometry(Runtime& rt);
  const ModelConfig cfg_;
  nn::ParameterStore store_;
  std::unique_ptr<nn::UNet> unet_;
  std::unique_ptr<nn::ShapeDecoder> dec_;
  std::unique_ptr<nn::LbsNet> lbs_;
  std::unique_ptr<nn::GridSampler> pose_sampler_, geom_sampler_;
  size_t pf_, gf_, G_, z_off_, z_count_;
  int frames_ = 0, Q_ = 0;
  bool cache_ = false, codes_only_ = false;
  nn::MapTensor d_unet_;
  nn::PointTensor w_cache_;
};

}  // namespace skirt::model
