// config.hpp: ModelConfig, the whole training and model configuration as data (JSON). Two presets:
// "paper" (the reference's sizes: 256^2 queries, coarse at 128^2, widths, epochs) and "quick" (sized
// for 2 CPU cores); every field can be overridden from JSON, and an unknown key is rejected with the
// list of valid ones. A key is declared here, in its struct, and once in config.cpp's key tables
// (name, member, range), which to_json, config_from_json and the override check all read. The method
// and the paper's ablations are switches of the same code:
//   SkiRT:          base_points "coarse", lbs_weights "predicted"
//   POP:            base_points "body",   lbs_weights "body"
//   ablation (a):   POP + point-adaptive weights on the displacement regulariser (adaptive_terms ["rgl"])
//   ablation (b):   POP with the pre-diffused field's weights (lbs_weights "field")
//   ablation (c):   POP with predicted weights and no coarse stage (base_points "body", lbs_weights "predicted")
// The released SkiRT code sets the L_LBS weight to 0 (method.md §4); the paper uses the field through
// L_LBS, which is our default; {"loss": {"lbs": 0}} gives the code's behaviour.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "field/field_grid.hpp"

namespace skirt::model {

// The fine stage's posmap size must be a multiple of this: the UNet halves its input 7 times.
constexpr int kPosmapResMultiple = 128;

enum class BasePoints { kCoarse, kBody };
enum class LbsWeights { kPredicted, kField, kBody };
enum class AdaptiveMode { kOff, kBinary, kSmooth };

struct CoarseConfig {
  int query_res = 128, epochs = 151, code_dim = 256, width = 256, pe_freqs = 6;
};

// fine.coarse_normal 3: within this distance (m) of its body point a coarse point's normal input is the
// template's, beyond twice it the coarse shape's (a skirt's hem stands > 4 cm off the legs).
constexpr float kCoarseNormalNear = 0.02f;

struct FineConfig {
  int query_res = 256, posmap_res = 128, epochs = 251, width = 256;
  int unet_nf = 32, pose_feat = 64, geom_feat = 64, geom_map_res = 128;
  int lbs_width = 256, lbs_pe_freqs = 6;
  // Adam steps that fit the LBS network to the pre-diffused field before the fine stage (0 = none,
  // as the released code; the SkiRT README calls the field an initialisation, which this realises).
  int lbs_warmup_steps = 0;
  // > 0: the LBS network predicts a correction of the pre-diffused field's weights, softmax(logits +
  // log(max(w_field, lbs_prior))), instead of the weights themselves (a departure from the reference,
  // which starts from uniform weights); 0: the reference's network.
  float lbs_prior = 0.f;
  // 1 (with lbs_prior and field.body_near): the network's logits are scaled by the point's freedom
  // (lbs_freedom: 0 where field.body_near gives the body's own weights, 1 beyond twice its distance),
  // so tight clothing keeps the body's weights exactly and only loose clothing's are learned. 0: the
  // prior alone (the network may move every point's weights).
  int lbs_pin = 0;
  // 1: the LBS network's losses (L_LBS, L_reproj) also train the geometry codes z_fine it reads, as in
  // the reference, where they share the feature map with the shape decoder; 0: only the LBS network.
  int lbs_code_grad = 1;
  // 1: the LBS network reads the query's canonical body point b-hat (3-D, shaped, no pose; the paper's
  // Eq. 7) instead of its UV (2-D, the released code: 0).
  int lbs_body_point = 0;
  int lbs_input_dims() const { return lbs_body_point ? 3 : 2; }
  // With coarse base points, the decoder's normal input: 0 the template body's normal at the query (the
  // released code), 1 the coarse shape's canonical normal instead, 2 both (3 more input channels), 3
  // the template's where the coarse point lies within kCoarseNormalNear of the body, the coarse one
  // beyond twice that (blended between), so it knows the orientation of the garment surface its base
  // point lies on where that is not the body's (coarse_normal_input()).
  int coarse_normal = 0;
  // > 0 (m): the base point is the body's own where the coarse shape lies within base_near of it, the
  // coarse shape's beyond twice that, blended between (body_near_blend, as field.body_near's weights), so
  // tight clothing starts at the body as POP's points do; 0: the coarse shape everywhere (the paper, and
  // configs stored before the key). Both presets: 0.02 with base_near_torso 1 (config.cpp; README, issue 15
  // sessions 22-24: on every query it costs CD on tight clothing).
  float base_near = 0.f;
  // 1: base_near reaches only the torso's queries (their body weights' dominant joint the pelvis, a spine,
  // neck or collar joint: regions.hpp), where a loose jacket's side meets its sleeve; the arms, legs and
  // head keep the coarse shape. 0: every query.
  int base_near_torso = 0;
};

struct LossConfig {
  float s2m = 1e4f, m2s = 1e4f, normal = 1.f, rgl = 2e3f, lbs = 50.f, reproj = 500.f, latent = 1.f;
  // L_reproj = mean |T' b-hat - b|^reproj_power: 1 as the paper's Eq. 10 (both presets), 2 as the
  // released code's squared norm (this default: what files written before the key trained with).
  float reproj_power = 2.f;
  // L_reproj only at points whose base point lies within this distance (metres) of its canonical body
  // point, i.e. where the coarse shape says the clothing is close to the body; 0: everywhere (the paper).
  float reproj_offset = 0.f;
  // 1: reproj_offset gates only the queries whose body weights are dominated by a leg joint (a skirt's
  // hem); elsewhere (a loose jacket's torso and arms) L_reproj applies at any offset. 0: all queries.
  int reproj_offset_legs = 0;
  // L_rgl's weight at the queries off the legs (torso, arms, head), as a factor of rgl: the displacement
  // a loose jacket's torso needs is penalised less than a skirt hem's. 1: every query alike (the paper,
  // POP, the ablations); SkiRT's method block: 0.2. Not with point-adaptive weights on rgl (refused).
  float rgl_off_legs = 1.f;
  // 1: rgl_off_legs reaches only the torso's queries (Region::kTorso); the arms and head keep rgl.
  int rgl_off_legs_torso = 0;
  int normal_start_epoch = 100;   // the normal term is scaled by 1e-6 before this epoch
  int adaptive_start_epoch = 10;  // point-adaptive weights are used for epochs > this
};

struct FieldSettings {  // the grid: x, y in [-xy_extent, xy_extent] at res_xy voxels, z likewise
  int res_xy = field::kReferenceResXY, res_z = field::kReferenceResZ;
  float xy_extent = field::kReferenceXYExtent, z_extent = field::kReferenceZExtent;
  // The smoother's blending length across the nearest-surface field's jumps (between the legs, under the
  // arms), in metres, so one value means the same on every grid (field/smoother.hpp gives the relation
  // to its fidelity). 0: the fixed fidelity 0.1 of avatars written before this key (4.7 cm on the
  // reference grid, 9.3 cm on the quick preset's, which blends the trouser legs).
  float blend = 0.f;
  // Voxels outside the body at most this far from its surface (metres) keep the nearest-surface weights
  // (the body's own), so a tight garment follows its limb while a loose one blends; 0: only the inside
  // is pinned, as the reference's field.
  float anchor = 0.f;
  // With coarse base points: the weights at a base point within this distance (metres) of its body point
  // are the body's own at the query (exact, no grid between), the field's beyond twice the distance,
  // linearly blended between; 0: the field's everywhere (the reference). The coarse shape says where
  // the clothing is tight (trouser legs, sleeves: the body's weights) and where loose (a skirt's hem).
  float body_near = 0.f;
  // 0: body_near leaves the legs (queries whose body point's dominant joint is a hip, knee, ankle or
  // foot) to the field, where a skirt's blending lives, and applies to the upper body only; 1: everywhere
  // (also for a body without joint names, where no query counts as a leg's); 2: on the legs only where
  // the base point is clearly nearer one leg than the other (leg_clarity: a trouser leg, not the part of
  // a skirt that hangs between the legs).
  int body_near_legs = 1;
};

struct ModelConfig {
  std::string preset = "quick";
  std::string method = "skirt";  // label for reports
  BasePoints base_points = BasePoints::kCoarse;
  LbsWeights lbs_weights = LbsWeights::kPredicted;
  AdaptiveMode adaptive = AdaptiveMode::kBinary;
  std::vector<std::string> adaptive_terms = {"lbs", "reproj"};  // which terms lambda multiplies
  int seed = 1;
  int batch = 4;
  int scan_points = 40000;  // scan points per frame used in training (deterministic subsample)
  float transf_scaling = 0.02f;
  float lr_network = 3e-4f, lr_codes = 5e-4f;
  // Each stage's learning rates fall along a half cosine from lr_anneal_from (a fraction of its epochs)
  // to lr_final times themselves at its last epoch; lr_final 1: constant rates (the reference).
  float lr_final = 1.f, lr_anneal_from = 0.5f;
  // The learning-rate multiplier of a stage's epoch (0-based) out of `epochs` (1 before the anneal).
  float lr_scale(int epoch, int epochs) const;
  int checkpoint_every = 20;  // epochs
  CoarseConfig coarse;
  FineConfig fine;
  LossConfig loss;
  FieldSettings field;

  bool needs_coarse() const { return base_points == BasePoints::kCoarse; }
  // The fine decoder reads the coarse shape's normals (fine.coarse_normal with coarse base points).
  bool coarse_normal_input() const { return needs_coarse() && fine.coarse_normal != 0; }
  // canonical_shape's normal blending distance: fine.coarse_normal 3's kCoarseNormalNear, else 0 (none).
  float coarse_normal_near() const { return fine.coarse_normal == 3 ? kCoarseNormalNear : 0.f; }
  bool predicts_weights() const { return lbs_weights == LbsWeights::kPredicted; }
  // Whether training needs the pre-diffused field at the base points: as the fixed weights, the L_LBS
  // target or the LBS network's prior.
  bool needs_field() const { return animation_needs_field() || (predicts_weights() && loss.lbs > 0); }
  // Whether animating needs it: as the fixed weights or the LBS network's prior (L_LBS is training only).
  bool animation_needs_field() const {
    return lbs_weights == LbsWeights::kField || (predicts_weights() && fine.lbs_prior > 0);
  }
  // Whether the LBS network is pinned to its prior by the points' freedom (fine.lbs_pin).
  bool pins_lbs() const { return predicts_weights() && fine.lbs_prior > 0 && fine.lbs_pin; }
  bool adaptive_on(const std::string& term) const;
};

// The default JSON document of a preset ("quick" or "paper"), with every key.
nlohmann::json preset_json(const std::string& preset);
// Named method/ablation overrides: "skirt", "pop", "ablation_a", "ablation_b", "ablation_c".
nlohmann::json method_json(const std::string& method);
std::vector<std::string> method_names();

// preset defaults, then the method's switches, then user overrides (unknown keys rejected).
ModelConfig make_config(const std::string& preset, const std::string& method = "skirt",
                        const nlohmann::json& overrides = nlohmann::json::object(),
                        const std::string& where = "config");
// Parses a complete document (as written by to_json): every value type- and range-checked before use;
// errors carry `code` (kInvalidArgument for a caller's config, kFormat for one stored in a file).
ModelConfig config_from_json(const nlohmann::json& j, const std::string& where,
                             ErrorCode code = ErrorCode::kInvalidArgument);
nlohmann::json to_json(const ModelConfig& c);

}  // namespace skirt::model
