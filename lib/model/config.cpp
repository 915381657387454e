// config.cpp: presets, method switches, JSON round trip and validation of ModelConfig.
#include "model/config.hpp"

#include <algorithm>

#include "io/json_config.hpp"
#include "runtime/error.hpp"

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
             const std::string& where) {
  const std::string s = j.at(key).get<std::string>();
  std::string valid;
  for (const auto& [name, v] : values) {
    if (name == s) return v;
    valid += (valid.empty() ? "" : ", ") + name;
  }
  fail(ErrorCode::kInvalidArgument, where + ": " + key + " = '" + s + "' is not one of: " + valid);
}

void check_range(bool ok, const std::string& where, const std::string& what) {
  if (!ok) fail(ErrorCode::kInvalidArgument, where + ": " + what);
}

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
                {"z_extent", c.field.z_extent}};
  return j;
}

ModelConfig config_from_json(const json& j, const std::string& where) {
  try {
    ModelConfig c;
    c.preset = j.at("preset").get<std::string>();
    c.method = j.at("method").get<std::string>();
    c.base_points =
        parse_enum<BasePoints>(j, "base_points", {{"coarse", BasePoints::kCoarse}, {"body", BasePoints::kBody}}, where);
    c.lbs_weights = parse_enum<LbsWeights>(
        j, "lbs_weights",
        {{"predicted", LbsWeights::kPredicted}, {"field", LbsWeights::kField}, {"body", LbsWeights::kBody}}, where);
    c.adaptive = parse_enum<AdaptiveMode>(
        j, "adaptive",
        {{"off", AdaptiveMode::kOff}, {"binary", AdaptiveMode::kBinary}, {"smooth", AdaptiveMode::kSmooth}}, where);
    c.adaptive_terms = j.at("adaptive_terms").get<std::vector<std::string>>();
    for (const auto& t : c.adaptive_terms)
      check_range(t == "lbs" || t == "reproj" || t == "rgl", where,
                  "adaptive_terms: '" + t + "' is not one of: lbs, reproj, rgl");
    c.seed = j.at("seed").get<int>();
    c.batch = j.at("batch").get<int>();
    c.scan_points = j.at("scan_points").get<int>();
    c.transf_scaling = j.at("transf_scaling").get<float>();
    c.lr_network = j.at("optim").at("lr_network").get<float>();
    c.lr_codes = j.at("optim").at("lr_codes").get<float>();
    c.checkpoint_every = j.at("checkpoint_every").get<int>();
    const auto& jc = j.at("coarse");
    c.coarse = {jc.at("query_res").get<int>(), jc.at("epochs").get<int>(), jc.at("code_dim").get<int>(),
                jc.at("width").get<int>(), jc.at("pe_freqs").get<int>()};
    const auto& jf = j.at("fine");
    c.fine.query_res = jf.at("query_res").get<int>();
    c.fine.posmap_res = jf.at("posmap_res").get<int>();
    c.fine.epochs = jf.at("epochs").get<int>();
    c.fine.width = jf.at("width").get<int>();
    c.fine.unet_nf = jf.at("unet_nf").get<int>();
    c.fine.pose_feat = jf.at("pose_feat").get<int>();
    c.fine.geom_feat = jf.at("geom_feat").get<int>();
    c.fine.geom_map_res = jf.at("geom_map_res").get<int>();
    c.fine.lbs_width = jf.at("lbs_width").get<int>();
    c.fine.lbs_pe_freqs = jf.at("lbs_pe_freqs").get<int>();
    c.fine.lbs_warmup_steps = jf.at("lbs_warmup_steps").get<int>();
    const auto& jl = j.at("loss");
    c.loss.s2m = jl.at("s2m").get<float>();
    c.loss.m2s = jl.at("m2s").get<float>();
    c.loss.normal = jl.at("normal").get<float>();
    c.loss.rgl = jl.at("rgl").get<float>();
    c.loss.lbs = jl.at("lbs").get<float>();
    c.loss.reproj = jl.at("reproj").get<float>();
    c.loss.latent = jl.at("latent").get<float>();
    c.loss.normal_start_epoch = jl.at("normal_start_epoch").get<int>();
    c.loss.adaptive_start_epoch = jl.at("adaptive_start_epoch").get<int>();
    const auto& jfl = j.at("field");
    c.field = {jfl.at("res_xy").get<int>(), jfl.at("res_z").get<int>(), jfl.at("xy_extent").get<float>(),
               jfl.at("z_extent").get<float>()};

    check_range(c.batch >= 1 && c.batch <= 64, where, "batch must be in [1, 64]");
    check_range(c.scan_points >= 100, where, "scan_points must be >= 100");
    check_range(c.coarse.query_res >= 16 && c.coarse.query_res <= 512, where, "coarse.query_res must be in [16, 512]");
    check_range(c.fine.query_res >= 16 && c.fine.query_res <= 512, where, "fine.query_res must be in [16, 512]");
    check_range(c.fine.posmap_res % 128 == 0 && c.fine.posmap_res > 0, where,
                "fine.posmap_res must be a multiple of 128 (the UNet halves it 7 times)");
    check_range(c.coarse.epochs >= 0 && c.fine.epochs >= 1, where, "epochs must be >= 1 (coarse may be 0)");
    check_range(c.coarse.width >= 16 && c.fine.width >= 16 && c.fine.lbs_width >= 16, where, "widths must be >= 16");
    check_range(c.fine.unet_nf >= 1 && c.fine.pose_feat >= 1 && c.fine.geom_feat >= 1, where,
                "unet_nf, pose_feat and geom_feat must be >= 1");
    check_range(c.fine.geom_map_res >= 4, where, "fine.geom_map_res must be >= 4");
    check_range(c.fine.lbs_warmup_steps >= 0, where, "fine.lbs_warmup_steps must be >= 0");
    check_range(c.checkpoint_every >= 1, where, "checkpoint_every must be >= 1");
    check_range(c.field.res_xy >= 4 && c.field.res_z >= 4, where, "field resolutions must be >= 4");
    check_range(c.lr_network > 0 && c.lr_codes > 0, where, "learning rates must be > 0");
    return c;
  } catch (const json::exception& e) {
    fail(ErrorCode::kInvalidArgument, where + ": " + e.what());
  }
}

json preset_json(const std::string& preset) {
  ModelConfig c;  // the struct defaults are the paper's sizes
  if (preset == "paper") {
    c.preset = "paper";
    return to_json(c);
  }
  if (preset != "quick")
    fail(ErrorCode::kInvalidArgument, "unknown config preset '" + preset + "' (valid: quick, paper)");
  // Sized for 2 CPU cores: the demo (synthesis, SkiRT, POP, animation, report) runs in minutes.
  c.preset = "quick";
  c.batch = 4;
  c.scan_points = 8000;
  c.coarse = {64, 20, 64, 128, 6};
  c.fine.query_res = 64;
  c.fine.posmap_res = 128;
  c.fine.epochs = 30;
  c.fine.width = 128;
  c.fine.unet_nf = 4;  // the UNet dominates a step on a CPU (~1.7 GFLOP/s direct convs on PoCL)
  c.fine.pose_feat = 16;
  c.fine.geom_feat = 16;
  c.fine.geom_map_res = 32;
  c.fine.lbs_width = 128;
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
