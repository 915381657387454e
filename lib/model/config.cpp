// config.cpp: presets, method switches, JSON round trip and validation of ModelConfig (every value
// type- and range-checked on load).
#include "model/config.hpp"

#include <algorithm>
#include <climits>
#include <cstdint>

#include "base/error.hpp"
#include "io/json_config.hpp"

namespace skirt::model {

using nlohmann::json;

namespace {

const char* base_name(BasePoints b) { return b == BasePoints::kCoarse ? "coarse" : "body"; }
const char* weights_name(LbsWeights w) {
  return w == LbsWeights::kPredicted ? "predicted" : w == LbsWeights::kField ? "field" : "body";
}
const char* adaptive_name(AdaptiveMode a) {
  return a == AdaptiveMode::kOff ? "off" : a == AdaptiveMode::kBinary ? "binary" : "smooth";
}

template <class E>
E parse_enum(const json& j, const char* key, const std::vector<std::pair<std::string, E>>& values,
             const std::string& where, ErrorCode code) {
  if (!j.contains(key)) fail(code, where + ": missing key '" + key + "'");
  const std::string s = io::json_string(j.at(key), where + ": " + key, code);
  std::string valid;
  for (const auto& [name, v] : values) {
    if (name == s) return v;
    valid += (valid.empty() ? "" : ", ") + name;
  }
  fail(code, where + ": " + key + " = '" + s + "' is not one of: " + valid);
}

void check_range(bool ok, const std::string& where, const std::string& what, ErrorCode code) {
  if (!ok) fail(code, where + ": " + what);
}

constexpr int kMaxScanPoints = 2000000, kMaxEpochs = 1000000, kMaxWidth = 4096, kMaxPeFreqs = 20;
constexpr double kMaxActivationBytes = 16.0 * (1u << 30);

}  // namespace

bool ModelConfig::adaptive_on(const std::string& term) const {
  return adaptive != AdaptiveMode::kOff &&
         std::find(adaptive_terms.begin(), adaptive_terms.end(), term) != adaptive_terms.end();
}

json to_json(const ModelConfig& c) {
  json j;
  j["preset"] = c.preset;
  j["method"] = c.method;
  j["base_points"] = base_name(c.base_points);
  j["lbs_weights"] = weights_name(c.lbs_weights);
  j["adaptive"] = adaptive_name(c.adaptive);
  j["adaptive_terms"] = c.adaptive_terms;
  j["seed"] = c.seed;
  j["batch"] = c.batch;
  j["scan_points"] = c.scan_points;
  j["transf_scaling"] = c.transf_scaling;
  j["optim"] = {{"lr_network", c.lr_network}, {"lr_codes", c.lr_codes}};
  j["checkpoint_every"] = c.checkpoint_every;
  j["coarse"] = {{"query_res", c.coarse.query_res},
                 {"epochs", c.coarse.epochs},
                 {"code_dim", c.coarse.code_dim},
                 {"width", c.coarse.width},
                 {"pe_freqs", c.coarse.pe_freqs}};
  const auto& f = c.fine;
  j["fine"] = {{"query_res", f.query_res},
               {"posmap_res", f.posmap_res},
               {"epochs", f.epochs},
               {"width", f.width},
               {"unet_nf", f.unet_nf},
               {"pose_feat", f.pose_feat},
               {"geom_feat", f.geom_feat},
               {"geom_map_res", f.geom_map_res},
               {"lbs_width", f.lbs_width},
               {"lbs_pe_freqs", f.lbs_pe_freqs},
               {"lbs_warmup_steps", f.lbs_warmup_steps}};
  const auto& l = c.loss;
  j["loss"] = {{"s2m", l.s2m},
               {"m2s", l.m2s},
               {"normal", l.normal},
               {"rgl", l.rgl},
               {"lbs", l.lbs},
               {"reproj", l.reproj},
               {"latent", l.latent},
               {"normal_start_epoch", l.normal_start_epoch},
               {"adaptive_start_epoch", l.adaptive_start_epoch}};
  j["field"] = {{"res_xy", c.field.res_xy},
                {"res_z", c.field.res_z},
                {"xy_extent", c.field.xy_extent},
                {"z_extent", c.field.z_extent},
                {"blend", c.field.blend}};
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
  auto section = [&](const char* name) -> const json& { return at(j, "", name); };
  auto i32 = [&](const json& obj, const char* sec, const char* key, long long lo, long long hi) {
    return static_cast<int>(
        io::json_int(at(obj, sec, key), lo, hi, where + ": " + sec + (*sec ? "." : "") + key, code));
  };
  auto f32 = [&](const json& obj, const char* sec, const char* key, double lo, double hi) {
    return io::json_float(at(obj, sec, key), lo, hi, where + ": " + sec + (*sec ? "." : "") + key, code);
  };
  auto str = [&](const json& obj, const char* key) {
    return io::json_string(at(obj, "", key), where + ": " + key, code);
  };
  if (!j.is_object()) fail(code, where + ": the config must be a JSON object");
  ModelConfig c;
  c.preset = str(j, "preset");
  c.method = str(j, "method");
  c.base_points = parse_enum<BasePoints>(j, "base_points",
                                         {{"coarse", BasePoints::kCoarse}, {"body", BasePoints::kBody}}, where, code);
  c.lbs_weights = parse_enum<LbsWeights>(
      j, "lbs_weights",
      {{"predicted", LbsWeights::kPredicted}, {"field", LbsWeights::kField}, {"body", LbsWeights::kBody}}, where, code);
  c.adaptive = parse_enum<AdaptiveMode>(
      j, "adaptive",
      {{"off", AdaptiveMode::kOff}, {"binary", AdaptiveMode::kBinary}, {"smooth", AdaptiveMode::kSmooth}}, where, code);
  const json& terms = section("adaptive_terms");
  if (!terms.is_array()) fail(code, where + ": adaptive_terms must be a list of names");
  c.adaptive_terms.clear();  // replaces the struct's default list
  for (const json& t : terms) {
    const std::string name = io::json_string(t, where + ": adaptive_terms entry", code);
    check_range(name == "lbs" || name == "reproj" || name == "rgl", where,
                "adaptive_terms: '" + name + "' is not one of: lbs, reproj, rgl", code);
    c.adaptive_terms.push_back(name);
  }
  c.seed = i32(j, "", "seed", INT32_MIN, INT32_MAX);
  c.batch = i32(j, "", "batch", 1, 64);
  c.scan_points = i32(j, "", "scan_points", 100, kMaxScanPoints);
  c.transf_scaling = f32(j, "", "transf_scaling", 0.0, 10.0);
  const json& jo = section("optim");
  c.lr_network = f32(jo, "optim", "lr_network", 0.0, 10.0);
  c.lr_codes = f32(jo, "optim", "lr_codes", 0.0, 10.0);
  c.checkpoint_every = i32(j, "", "checkpoint_every", 1, kMaxEpochs);
  const json& jc = section("coarse");
  c.coarse.query_res = i32(jc, "coarse", "query_res", 16, 512);
  c.coarse.epochs = i32(jc, "coarse", "epochs", 0, kMaxEpochs);
  c.coarse.code_dim = i32(jc, "coarse", "code_dim", 1, kMaxWidth);
  c.coarse.width = i32(jc, "coarse", "width", 16, kMaxWidth);
  c.coarse.pe_freqs = i32(jc, "coarse", "pe_freqs", 0, kMaxPeFreqs);
  const json& jf = section("fine");
  c.fine.query_res = i32(jf, "fine", "query_res", 16, 512);
  c.fine.posmap_res = i32(jf, "fine", "posmap_res", 128, 1024);
  c.fine.epochs = i32(jf, "fine", "epochs", 1, kMaxEpochs);
  c.fine.width = i32(jf, "fine", "width", 16, kMaxWidth);
  c.fine.unet_nf = i32(jf, "fine", "unet_nf", 1, 256);
  c.fine.pose_feat = i32(jf, "fine", "pose_feat", 1, kMaxWidth);
  c.fine.geom_feat = i32(jf, "fine", "geom_feat", 1, kMaxWidth);
  c.fine.geom_map_res = i32(jf, "fine", "geom_map_res", 4, 1024);
  c.fine.lbs_width = i32(jf, "fine", "lbs_width", 16, kMaxWidth);
  c.fine.lbs_pe_freqs = i32(jf, "fine", "lbs_pe_freqs", 0, kMaxPeFreqs);
  c.fine.lbs_warmup_steps = i32(jf, "fine", "lbs_warmup_steps", 0, 10000000);
  const json& jl = section("loss");
  c.loss.s2m = f32(jl, "loss", "s2m", 0.0, 1e9);
  c.loss.m2s = f32(jl, "loss", "m2s", 0.0, 1e9);
  c.loss.normal = f32(jl, "loss", "normal", 0.0, 1e9);
  c.loss.rgl = f32(jl, "loss", "rgl", 0.0, 1e9);
  c.loss.lbs = f32(jl, "loss", "lbs", 0.0, 1e9);
  c.loss.reproj = f32(jl, "loss", "reproj", 0.0, 1e9);
  c.loss.latent = f32(jl, "loss", "latent", 0.0, 1e9);
  c.loss.normal_start_epoch = i32(jl, "loss", "normal_start_epoch", 0, kMaxEpochs);
  c.loss.adaptive_start_epoch = i32(jl, "loss", "adaptive_start_epoch", 0, kMaxEpochs);
  const json& jfl = section("field");
  c.field.res_xy = i32(jfl, "field", "res_xy", 4, 512);
  c.field.res_z = i32(jfl, "field", "res_z", 4, 512);
  c.field.xy_extent = f32(jfl, "field", "xy_extent", 1e-3, 100.0);
  c.field.z_extent = f32(jfl, "field", "z_extent", 1e-3, 100.0);
  // Absent from avatars and checkpoints written before the key: the old fixed fidelity (blend 0).
  c.field.blend = jfl.is_object() && !jfl.contains("blend") ? 0.f : f32(jfl, "field", "blend", 0.0, 1.0);

  check_range(c.fine.posmap_res % 128 == 0, where,
              "fine.posmap_res must be a multiple of 128 (the UNet halves it 7 times)", code);
  check_range(c.lr_network > 0 && c.lr_codes > 0, where, "learning rates must be > 0", code);
  // Per-value bounds still multiply: bound the largest activation (batch x queries x width floats).
  const double fine_act =
      4.0 * c.batch * c.fine.query_res * c.fine.query_res * std::max(c.fine.width, c.fine.lbs_width);
  const double coarse_act = 4.0 * c.batch * c.coarse.query_res * c.coarse.query_res * c.coarse.width;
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
  if (preset == "paper") {
    c.preset = "paper";
    return to_json(c);
  }
  if (preset != "quick")
    fail(ErrorCode::kInvalidArgument, "unknown config preset '" + preset + "' (valid: quick, paper)");
  // Sized for 2 CPU cores: `bash scripts/run.sh` (the demo at 64 + 16 frames, SkiRT and POP) within 20
  // minutes. Re-sized after the step got ~3x faster (issue 14 item 7), by bench_train_step's CPU time per
  // step against the old preset's (nf 4, 16 features; 0.49 s on 2 quiet cores) and by demo runs.
  c.preset = "quick";
  c.batch = 4;
  c.scan_points = 8000;
  c.coarse = {64, 20, 64, 128, 6};  // the coarse shape is smooth; a coarse step is ~0.3 s quiet already
  // 64^2 (~2,390 points) kept: decoder, LBS net and nearest neighbours grow with the queries; 80^2 with
  // the UNet below made a demo's fine steps 2.4x the old ones and run.sh ~21 min.
  c.fine.query_res = 64;
  c.fine.posmap_res = 128;
  c.fine.epochs = 30;     // kept, and lr 1e-3 with it: no measurement here says networks beat epochs
  c.fine.width = 128;     // 256 (with the LBS net's) alone cost 2.1x the old step: the decoder dominates
  c.fine.unet_nf = 16;    // nf 32 alone cost 1.8x the old step; nf 16 with 64-channel features 1.3-1.9x
  c.fine.pose_feat = 64;  // the paper's
  c.fine.geom_feat = 64;
  c.fine.geom_map_res = 64;  // half the paper's 128 (the geometry features' map; cheap)
  c.fine.lbs_width = 128;    // kept: the LBS net is already ~18% of the old step (bench phases)
  c.fine.lbs_warmup_steps = 200;
  c.loss.normal_start_epoch = 12;
  c.loss.adaptive_start_epoch = 3;
  c.lr_network = 1e-3f;  // fewer epochs: a larger step (the reference's 3e-4 needs 251 epochs)
  c.lr_codes = 1e-3f;
  c.checkpoint_every = 10;
  c.field = {64, 26, 1.f, 0.4f};
  return to_json(c);
}

std::vector<std::string> method_names() { return {"skirt", "pop", "ablation_a", "ablation_b", "ablation_c"}; }

json method_json(const std::string& m) {
  if (m == "skirt") return {{"method", "skirt"}, {"base_points", "coarse"}, {"lbs_weights", "predicted"}};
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
  std::string valid;
  for (const auto& n : method_names()) valid += (valid.empty() ? "" : ", ") + n;
  fail(ErrorCode::kInvalidArgument, "unknown method '" + m + "' (valid: " + valid + ")");
}

ModelConfig make_config(const std::string& preset, const std::string& method, const json& overrides,
                        const std::string& where) {
  json j = preset_json(preset);
  io::merge_overrides(j, method_json(method), "method " + method);
  if (!overrides.is_null() && !overrides.empty()) io::merge_overrides(j, overrides, where);
  return config_from_json(j, where);
}

}  // namespace skirt::model
