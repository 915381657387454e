// config.cpp: presets, method switches, JSON round trip and validation of ModelConfig (every value
// type- and range-checked on load). Each key is declared once, in the tables below: to_json writes
// them, config_from_json reads and checks them, and merge_overrides rejects any key they lack.
#include "model/config.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <utility>

#include "base/error.hpp"
#include "io/json_config.hpp"

namespace skirt::model {

using nlohmann::json;

namespace {

template <class E>
using EnumNames = std::vector<std::pair<std::string, E>>;

const EnumNames<BasePoints> kBasePointsNames = {{"coarse", BasePoints::kCoarse}, {"body", BasePoints::kBody}};
const EnumNames<LbsWeights> kLbsWeightsNames = {
    {"predicted", LbsWeights::kPredicted}, {"field", LbsWeights::kField}, {"body", LbsWeights::kBody}};
const EnumNames<AdaptiveMode> kAdaptiveNames = {
    {"off", AdaptiveMode::kOff}, {"binary", AdaptiveMode::kBinary}, {"smooth", AdaptiveMode::kSmooth}};
const std::vector<std::string> kAdaptiveTerms = {"lbs", "reproj", "rgl"};

template <class E>
const std::string& enum_name(const EnumNames<E>& names, E v) {
  for (const auto& [name, value] : names)
    if (value == v) return name;
  fail(ErrorCode::kInternal, "config: enum value without a name");
}

std::string joined(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

// One numeric key of a section struct S: its name, the member it is stored in (an int or a float) and
// the range a loaded value must lie in. An optional key may be absent from a stored config (it keeps
// the struct's default: the behaviour of files written before the key existed).
template <class S>
struct NumKey {
  const char* name;
  int S::*as_int;
  float S::*as_float;
  double lo, hi;
  bool optional;
};
template <class S>
NumKey<S> int_key(const char* name, int S::*m, long long lo, long long hi, bool optional = false) {
  return {name, m, nullptr, static_cast<double>(lo), static_cast<double>(hi), optional};
}
template <class S>
NumKey<S> float_key(const char* name, float S::*m, double lo, double hi, bool optional = false) {
  return {name, nullptr, m, lo, hi, optional};
}

constexpr int kMaxScanPoints = 2000000, kMaxEpochs = 1000000, kMaxWidth = 4096, kMaxPeFreqs = 20;
constexpr int kMaxQueryRes = 512, kMaxLossWeight = 1000000000, kMaxLr = 10;
constexpr double kMaxActivationBytes = 16.0 * (1u << 30);

// One key per line (clang-format would pack them).
// clang-format off
using M = ModelConfig;
const std::vector<NumKey<M>> kTopKeys = {
    int_key<M>("seed", &M::seed, INT32_MIN, INT32_MAX),
    int_key<M>("batch", &M::batch, 1, 64),
    int_key<M>("scan_points", &M::scan_points, 100, kMaxScanPoints),
    float_key<M>("transf_scaling", &M::transf_scaling, 0.0, 10.0),
    int_key<M>("checkpoint_every", &M::checkpoint_every, 1, kMaxEpochs),
};
const std::vector<NumKey<M>> kOptimKeys = {
    float_key<M>("lr_network", &M::lr_network, 0.0, kMaxLr),
    float_key<M>("lr_codes", &M::lr_codes, 0.0, kMaxLr),
    float_key<M>("lr_final", &M::lr_final, 0.0, 1.0, true),              // absent before the key: 1 (constant)
    float_key<M>("lr_anneal_from", &M::lr_anneal_from, 0.0, 1.0, true),  // absent before the key: 0.5
};
using C = CoarseConfig;
const std::vector<NumKey<C>> kCoarseKeys = {
    int_key<C>("query_res", &C::query_res, 16, kMaxQueryRes), int_key<C>("epochs", &C::epochs, 0, kMaxEpochs),
    int_key<C>("code_dim", &C::code_dim, 1, kMaxWidth),       int_key<C>("width", &C::width, 16, kMaxWidth),
    int_key<C>("pe_freqs", &C::pe_freqs, 0, kMaxPeFreqs),
};
using F = FineConfig;
const std::vector<NumKey<F>> kFineKeys = {
    int_key<F>("query_res", &F::query_res, 16, kMaxQueryRes),
    int_key<F>("posmap_res", &F::posmap_res, kPosmapResMultiple, 1024),
    int_key<F>("epochs", &F::epochs, 1, kMaxEpochs),
    int_key<F>("width", &F::width, 16, kMaxWidth),
    int_key<F>("unet_nf", &F::unet_nf, 1, 256),
    int_key<F>("pose_feat", &F::pose_feat, 1, kMaxWidth),
    int_key<F>("geom_feat", &F::geom_feat, 1, kMaxWidth),
    int_key<F>("geom_map_res", &F::geom_map_res, 4, 1024),
    int_key<F>("lbs_width", &F::lbs_width, 16, kMaxWidth),
    int_key<F>("lbs_pe_freqs", &F::lbs_pe_freqs, 0, kMaxPeFreqs),
    int_key<F>("lbs_warmup_steps", &F::lbs_warmup_steps, 0, 10000000),
    // Absent from avatars written before the key: no prior.
    float_key<F>("lbs_prior", &F::lbs_prior, 0.0, 1.0, true),
    int_key<F>("lbs_code_grad", &F::lbs_code_grad, 0, 1, true),  // absent before the key: 1 (the reference)
    int_key<F>("lbs_pin", &F::lbs_pin, 0, 1, true),                // absent before the key: 0 (off)
    int_key<F>("lbs_body_point", &F::lbs_body_point, 0, 1, true),  // absent before the key: 0 (UV)
    int_key<F>("coarse_normal", &F::coarse_normal, 0, 3, true),    // absent before the key: 0 (template)
    float_key<F>("base_near", &F::base_near, 0.0, 1.0, true),      // absent before the key: 0 (off)
    int_key<F>("base_near_torso", &F::base_near_torso, 0, 1, true),  // absent before the key: 0 (every query)
};
using L = LossConfig;
const std::vector<NumKey<L>> kLossKeys = {
    float_key<L>("s2m", &L::s2m, 0.0, kMaxLossWeight),
    float_key<L>("m2s", &L::m2s, 0.0, kMaxLossWeight),
    float_key<L>("normal", &L::normal, 0.0, kMaxLossWeight),
    float_key<L>("rgl", &L::rgl, 0.0, kMaxLossWeight),
    float_key<L>("lbs", &L::lbs, 0.0, kMaxLossWeight),
    float_key<L>("reproj", &L::reproj, 0.0, kMaxLossWeight),
    float_key<L>("latent", &L::latent, 0.0, kMaxLossWeight),
    // Absent from avatars written before the key: the squared norm.
    float_key<L>("reproj_power", &L::reproj_power, 0.5, 2.0, true),
    float_key<L>("reproj_offset", &L::reproj_offset, 0.0, 1.0, true),  // absent before the key: 0 (off)
    int_key<L>("reproj_offset_legs", &L::reproj_offset_legs, 0, 1, true),  // absent before the key: 0 (all)
    float_key<L>("rgl_off_legs", &L::rgl_off_legs, 0.0, 1e3, true),  // absent before the key: 1 (every query)
    int_key<L>("rgl_off_legs_torso", &L::rgl_off_legs_torso, 0, 1, true),  // absent before the key: 0
    int_key<L>("normal_start_epoch", &L::normal_start_epoch, 0, kMaxEpochs),
    int_key<L>("adaptive_start_epoch", &L::adaptive_start_epoch, 0, kMaxEpochs),
};
using G = FieldSettings;
const std::vector<NumKey<G>> kFieldKeys = {
    int_key<G>("res_xy", &G::res_xy, 4, 512),
    int_key<G>("res_z", &G::res_z, 4, 512),
    float_key<G>("xy_extent", &G::xy_extent, 1e-3, 100.0),
    float_key<G>("z_extent", &G::z_extent, 1e-3, 100.0),
    // Absent from avatars and checkpoints written before the key: the old fixed fidelity (blend 0).
    float_key<G>("blend", &G::blend, 0.0, 1.0, true),
    float_key<G>("anchor", &G::anchor, 0.0, 1.0, true),
    float_key<G>("body_near", &G::body_near, 0.0, 1.0, true),     // absent before the key: 0 (off)
    int_key<G>("body_near_legs", &G::body_near_legs, 0, 2, true),  // absent before the key: 1
};

// clang-format on

// Calls f(section name, its keys, the struct holding them) for every numeric section ("" = top level).
template <class Config, class Fn>
void for_each_section(Config& c, Fn&& f) {
  f("", kTopKeys, c);
  f("optim", kOptimKeys, c);
  f("coarse", kCoarseKeys, c.coarse);
  f("fine", kFineKeys, c.fine);
  f("loss", kLossKeys, c.loss);
  f("field", kFieldKeys, c.field);
}

void check_range(bool ok, const std::string& where, const std::string& what, ErrorCode code) {
  if (!ok) fail(code, where + ": " + what);
}

}  // namespace

float ModelConfig::lr_scale(int epoch, int epochs) const {
  const double from = double(lr_anneal_from) * epochs, span = epochs - 1 - from;
  if (lr_final >= 1.f || epoch <= from) return 1.f;
  if (span <= 0) return lr_final;
  const double t = std::min(1.0, (epoch - from) / span);  // 0 at the anneal's start, 1 at the last epoch
  return static_cast<float>(lr_final + (1.0 - lr_final) * 0.5 * (1.0 + std::cos(std::acos(-1.0) * t)));
}

bool ModelConfig::adaptive_on(const std::string& term) const {
  return adaptive != AdaptiveMode::kOff &&
         std::find(adaptive_terms.begin(), adaptive_terms.end(), term) != adaptive_terms.end();
}

json to_json(const ModelConfig& c) {
  json j;
  j["preset"] = c.preset;
  j["method"] = c.method;
  j["base_points"] = enum_name(kBasePointsNames, c.base_points);
  j["lbs_weights"] = enum_name(kLbsWeightsNames, c.lbs_weights);
  j["adaptive"] = enum_name(kAdaptiveNames, c.adaptive);
  j["adaptive_terms"] = c.adaptive_terms;
  for_each_section(c, [&](const char* section, const auto& keys, const auto& s) {
    json& out = *section ? j[section] : j;
    for (const auto& k : keys) {
      if (k.as_int)
        out[k.name] = s.*k.as_int;
      else
        out[k.name] = s.*k.as_float;
    }
  });
  return j;
}

ModelConfig config_from_json(const json& j, const std::string& where, ErrorCode code) {
  // Every value is type- and range-checked before it is converted (1e300 into an int is undefined) and
  // before anything is sized from it: an avatar file with a decoder width of 2^20 is refused here.
  auto at = [&](const json& obj, const char* section, const char* key) -> const json& {
    const std::string name = std::string(section) + (*section ? "." : "") + key;
    if (!obj.is_object()) fail(code, where + ": '" + section + "' must be an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(code, where + ": missing key '" + name + "'");
    return *it;
  };
  auto str = [&](const char* key) { return io::json_string(at(j, "", key), where + ": " + key, code); };
  auto enumerated = [&](const char* key, const auto& names) {
    const std::string s = str(key);
    std::vector<std::string> valid;
    for (const auto& [name, v] : names) {
      if (name == s) return v;
      valid.push_back(name);
    }
    fail(code, where + ": " + key + " = '" + s + "' is not one of: " + joined(valid));
  };
  if (!j.is_object()) fail(code, where + ": the config must be a JSON object");
  ModelConfig c;
  c.preset = str("preset");
  c.method = str("method");
  c.base_points = enumerated("base_points", kBasePointsNames);
  c.lbs_weights = enumerated("lbs_weights", kLbsWeightsNames);
  c.adaptive = enumerated("adaptive", kAdaptiveNames);
  const json& terms = at(j, "", "adaptive_terms");
  if (!terms.is_array()) fail(code, where + ": adaptive_terms must be a list of names");
  c.adaptive_terms.clear();  // replaces the struct's default list
  for (const json& t : terms) {
    const std::string name = io::json_string(t, where + ": adaptive_terms entry", code);
    check_range(std::find(kAdaptiveTerms.begin(), kAdaptiveTerms.end(), name) != kAdaptiveTerms.end(), where,
                "adaptive_terms: '" + name + "' is not one of: " + joined(kAdaptiveTerms), code);
    c.adaptive_terms.push_back(name);
  }
  for_each_section(c, [&](const char* section, const auto& keys, auto& s) {
    const json& obj = *section ? at(j, "", section) : j;
    for (const auto& k : keys) {
      if (k.optional && obj.is_object() && !obj.contains(k.name)) continue;  // keeps the default
      const json& v = at(obj, section, k.name);
      const std::string what = where + ": " + section + (*section ? "." : "") + k.name;
      if (k.as_int)
        s.*k.as_int =
            static_cast<int>(io::json_int(v, static_cast<long long>(k.lo), static_cast<long long>(k.hi), what, code));
      else
        s.*k.as_float = io::json_float(v, k.lo, k.hi, what, code);
    }
  });

  check_range(
      c.fine.posmap_res % kPosmapResMultiple == 0, where,
      "fine.posmap_res must be a multiple of " + std::to_string(kPosmapResMultiple) + " (the UNet halves it 7 times)",
      code);
  check_range(c.lr_network > 0 && c.lr_codes > 0, where, "learning rates must be > 0", code);
  check_range(c.loss.rgl_off_legs == 1.f || !c.adaptive_on("rgl"), where,
              "loss.rgl_off_legs and point-adaptive weights on rgl do not combine: set rgl_off_legs to 1 (SkiRT's "
              "default is 0.2) or leave rgl out of adaptive_terms",
              code);
  // Per-value bounds still multiply: bound the largest activation (batch x queries x width floats).
  const double fine_act =
      double(sizeof(float)) * c.batch * c.fine.query_res * c.fine.query_res * std::max(c.fine.width, c.fine.lbs_width);
  const double coarse_act = double(sizeof(float)) * c.batch * c.coarse.query_res * c.coarse.query_res * c.coarse.width;
  check_range(std::max(fine_act, coarse_act) <= kMaxActivationBytes, where,
              "batch x query_res^2 x width needs " +
                  std::to_string(static_cast<long long>(std::max(fine_act, coarse_act) / (1 << 20))) +
                  " MiB per layer activation, more than the " +
                  std::to_string(static_cast<long long>(kMaxActivationBytes / (1 << 20))) + " MiB allowed",
              code);
  return c;
}

json preset_json(const std::string& preset) {
  ModelConfig c;  // the struct defaults are the paper's sizes
  // L_reproj as the paper's Eq. 10 (the norm; the struct keeps the released code's square, which files
  // written before the key used). Measured (issue 15, quick preset, seeds 1 / 2): T-shirt + trousers CD
  // 5.64 -> 4.27 / 4.21, NML 1.74 -> 1.51 / 1.47, the trouser legs no longer blended; long dress CD
  // 18.3 / 20.0 -> 19.1 / 21.7, NML 2.11 / 2.05 -> 2.03 / 2.21 (the worst outfit's gap to POP: 36 % -> 7 %).
  c.loss.reproj_power = 1.f;
  // The LBS weights where the coarse shape says the clothing is tight: the body's own (body_near, 4 cm,
  // fading out by 8 cm), and the network a correction of those (lbs_prior). Issue 15, quick preset,
  // seeds 1 / 2: NML better on all four outfits; see the README's method notes for the figures. On the
  // legs too (body_near_legs 1; session 14's 2 kept the field where a point lies between the legs): with
  // the pin below, session 19, three seeds, SkiRT's NML gap to POP fell on all four outfits (T-shirt +
  // trousers +2.3 -> +1.1 %, jacket +2.1 -> +1.0 %, long dress +3.8 -> +2.8 %; README).
  c.field.body_near = 0.04f;
  c.field.body_near_legs = 1;
  c.fine.lbs_prior = 1e-4f;
  // ... and kept there (fine.lbs_pin): the network's logits scaled by the point's freedom, 0 where the
  // blend gives the body's weights, so only the looser clothing's weights are learned. Session 18, quick
  // preset, seeds 1 / 2, SkiRT's CD / NML gaps to POP: long dress -13.1 / +4.5 % -> -22.8 / +4.3 %,
  // T-shirt + trousers -0.0 / +4.1 % -> -1.0 / +3.0 %; long skirt and jacket within noise (README).
  c.fine.lbs_pin = 1;
  // The fine decoder's normal input: the coarse shape's normal where the coarse point stands more than
  // 4 cm off the body (a skirt's hem), the template's within 2 cm (coarse_normal 3). Issue 15, session
  // 15, quick preset, seeds 1 / 2: NML better on all four outfits; see the README's method notes.
  c.fine.coarse_normal = 3;
  // L_reproj only where the coarse point lies within 4 cm of its body point (loss.reproj_offset): on a
  // skirt's hem the term pinned each point to one leg (the body's weights at its query), so in unseen
  // strides the hem tore along the legs; freed, it blends them as the field does. Issue 15, session 17,
  // quick preset: long dress lower legs, both legs blended at 9.7 % of points (5.0 %), m2s 17.3 (20.3).
  c.loss.reproj_offset = 0.04f;
  // ... on the legs' queries only (reproj_offset_legs): a loose jacket's torso and sleeves keep L_reproj,
  // which holds their weights to the body's. Session 18, quick preset, jacket + trousers, seeds 1 / 2: NML
  // against POP's +3.9 / +3.2 % -> -0.6 / +2.6 %; a skirt's hem lies on leg queries, gated as before.
  c.loss.reproj_offset_legs = 1;
  // Each stage's rates fall along a half cosine over its second half to a tenth (a departure: the
  // reference keeps them constant). Session 17, quick preset, seeds 1 / 2: SkiRT's CD lower on both
  // outfits measured, POP's NML too; see the README's method notes.
  c.lr_final = 0.1f;
  // The base point on the torso is the body's own where the coarse shape lies within 2 cm of it, the
  // coarse shape's beyond 4 cm (fine.base_near, base_near_torso; with the rgl_off_legs of SkiRT's method
  // block below). Issue 15, sessions 22-24, quick preset, seeds 1 / 2: SkiRT's CD below POP's and its NML
  // within 2 % of POP's on all four outfits (README's method notes); a jacket's sleeve crease 3.03 -> 2.94.
  c.fine.base_near = 0.02f;
  c.fine.base_near_torso = 1;
  if (preset == "paper") {
    c.preset = "paper";
    return to_json(c);
  }
  if (preset != "quick")
    fail(ErrorCode::kInvalidArgument, "unknown config preset '" + preset + "' (valid: quick, paper)");
  // Sized for 2 CPU cores: `bash scripts/run.sh` (the demo at 64 + 16 frames, SkiRT and POP) within 20
  // minutes. Re-sized twice as the step got faster (issue 14 item 7): UNet and features first (an AVX-512
  // Xeon, bench/NOTES-quicksize.md), then the fine queries (an AVX2 EPYC, where the step had become 0.27 s
  // and run.sh 6.4 min), by bench_train_step per step and by demo runs. Kept at the paper's values: batch
  // 4, coarse.query_res and fine.posmap_res 128, pose and geometry features 64, PE frequencies.
  c.preset = "quick";
  c.scan_points = 8000;  // 16,000 at 128^2 queries: +15 % per step, CD / NML level (3.12 / 1.48)
  // The coarse shape at the fine queries' 128^2 (the paper's coarse resolution): it is SkiRT's base, and
  // at 64^2 that base trailed the body as POP's on tight clothing (T-shirt + trousers, seeds 1 / 2: CD
  // 3.10 / 3.11 -> 2.84 / 2.96, NML 1.469 / 1.499 -> 1.445 / 1.480; POP 2.87 / 2.88; long dress CD 14.6 ->
  // 12.0). A coarse step 0.105 -> 0.45 s: run.sh's demo 13.3 -> 16.0 min quiet here.
  c.coarse.query_res = 128;
  c.coarse.epochs = 20;
  c.coarse.code_dim = 64;
  c.coarse.width = 128;
  // 128^2 (~9,500 points; the paper's 256^2 has ~47,900): the query density is what the Chamfer distance
  // measures first (at 64^2 the points lie ~2.7 cm apart). Issue 14 item 7, T-shirt + trousers, seed 1:
  // 64^2 -> 128^2 took SkiRT's CD 4.22 -> 3.10 and POP's 4.16 -> 2.87, where decoders and LBS net 256
  // wide with UNet nf 32 at 64^2 (the same step cost) gave 4.15 / 4.20; run.sh's demo 6.4 -> 13.3 min.
  c.fine.query_res = 128;
  c.fine.epochs = 30;               // kept, and lr 1e-3 with it: no measurement here says networks beat epochs
  c.fine.width = 128;               // 256 (with the LBS net's) alone cost 2.1x the old step: the decoder dominates
  c.fine.unet_nf = 16;              // nf 32 at 128^2: +13 % per step, CD/NML level (3.06 / 1.47 vs 3.10 / 1.47)
  c.fine.geom_map_res = 64;         // half the paper's 128 (the geometry features' map; cheap)
  c.fine.lbs_width = 128;           // kept: the LBS net is already ~18% of the old step (bench phases)
  c.fine.lbs_warmup_steps = 200;    // cut from 300 with the epochs (1864a50); no measurement of its own
  c.loss.normal_start_epoch = 12;   // 2/5 of the fine epochs, as the paper's 100 of 251
  c.loss.adaptive_start_epoch = 3;  // a tenth of the fine epochs (the paper's 10 of 251); not measured
  c.lr_network = 1e-3f;             // fewer epochs: a larger step (the reference's 3e-4 needs 251 epochs)
  c.lr_codes = 1e-3f;
  c.checkpoint_every = 10;  // three checkpoints per fine stage
  // The field grid at about half the reference's cells per axis over the same extent (x, y in [-1, 1],
  // z in [-0.4, 0.4]), since the first quick preset (2be0a45); the diffusion's cost grows with the cells.
  c.field.res_xy = 64;
  c.field.res_z = 26;
  return to_json(c);
}

std::vector<std::string> method_names() { return {"skirt", "pop", "ablation_a", "ablation_b", "ablation_c"}; }

json method_json(const std::string& m) {
  // SkiRT's L_rgl five times the reference's 2e3 (both presets; a departure: the reference uses 2e3 for
  // both methods). The displacement it regularises starts at the coarse shape, which already carries the
  // clothing, so what it limits is the pose-dependent part, which in unseen strides extrapolates (a
  // skirt's hem leaving the scan); POP's starts at the body and must reach the clothing (at 1e4 POP was
  // worse: long dress CD / NML 13.12 / 1.725 -> 14.97 / 1.753, T-shirt + trousers 2.890 / 1.331 -> 3.073
  // / 1.349, seed 1). Session 19, quick preset, SkiRT over three seeds: see the README's method notes.
  // Off the legs a fifth of it (rgl_off_legs 0.2, a departure too): a loose jacket's torso needs
  // displacement a skirt's hem must not have (session 24, with base_near above: README).
  if (m == "skirt")
    return {{"method", "skirt"},
            {"base_points", "coarse"},
            {"lbs_weights", "predicted"},
            {"loss", {{"rgl", 1e4}, {"rgl_off_legs", 0.2}}}};
  if (m == "pop") return {{"method", "pop"}, {"base_points", "body"}, {"lbs_weights", "body"}, {"adaptive", "off"}};
  if (m == "ablation_a")
    return {{"method", "ablation_a"},
            {"base_points", "body"},
            {"lbs_weights", "body"},
            {"adaptive", "binary"},
            {"adaptive_terms", {"rgl"}}};
  if (m == "ablation_b")
    return {{"method", "ablation_b"}, {"base_points", "body"}, {"lbs_weights", "field"}, {"adaptive", "off"}};
  if (m == "ablation_c") return {{"method", "ablation_c"}, {"base_points", "body"}, {"lbs_weights", "predicted"}};
  fail(ErrorCode::kInvalidArgument, "unknown method '" + m + "' (valid: " + joined(method_names()) + ")");
}

ModelConfig make_config(const std::string& preset, const std::string& method, const json& overrides,
                        const std::string& where) {
  json j = preset_json(preset);
  io::merge_overrides(j, method_json(method), "method " + method);
  if (!overrides.is_null() && !overrides.empty()) io::merge_overrides(j, overrides, where);
  return config_from_json(j, where);
}

}  // namespace skirt::model
