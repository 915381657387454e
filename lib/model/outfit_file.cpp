// outfit_file.cpp: writing and checking the avatar file's outfit sections.
#include "model/outfit_file.hpp"

#include <cmath>

#include "base/error.hpp"
#include "io/json_config.hpp"
#include "model/outfits.hpp"

namespace skirt::model {

namespace {
using Member = std::vector<float> Outfit::*;
const std::pair<const char*, Member> kSections[] = {{"outfit_z_fine", &Outfit::z_fine},
                                                    {"outfit_z_coarse", &Outfit::z_coarse},
                                                    {"outfit_coarse_points", &Outfit::coarse_points},
                                                    {"outfit_w_field", &Outfit::w_field}};
}  // namespace

void save_outfits(BinWriter& w, const Avatar& a) {
  nlohmann::json names = nlohmann::json::array();
  for (const auto& o : a.outfits) names.push_back(o.name);
  const CodeLayout& l = a.code_layout;
  const nlohmann::json j = {
      {"names", names}, {"selected", a.outfit}, {"layout", {l.fine_off, l.fine_n, l.coarse_off, l.coarse_n}}};
  w.add("outfits", j.dump());
  for (const auto& [tag, member] : kSections) {
    std::vector<float> all;
    for (const auto& o : a.outfits) all.insert(all.end(), (o.*member).begin(), (o.*member).end());
    w.add(tag, all);
  }
}

void load_outfits(const BinReader& r, const std::string& path, Avatar& a) {
  const std::string bad = path + ": damaged outfit sections: ";
  nlohmann::json j;
  try {
    j = io::parse_json(r.text("outfits"), path + ": outfits");
  } catch (const Error&) {
    fail(ErrorCode::kFormat, bad + "the outfit list is not JSON");
  }
  if (!j.is_object() || !j.contains("names") || !j["names"].is_array() || j["names"].empty() ||
      j["names"].size() > 100000 || !j.contains("selected") || !j.contains("layout") || !j["layout"].is_array() ||
      j["layout"].size() != 4)
    fail(ErrorCode::kFormat, bad + "the outfit list lacks names, selected or layout");
  const size_t n = j["names"].size();
  const int sel = io::json_int(j["selected"], 0, static_cast<long long>(n) - 1, path + ": outfits: selected");
  size_t lay[4];
  for (int i = 0; i < 4; ++i)
    lay[i] = static_cast<size_t>(io::json_int(j["layout"][i], 0, 1LL << 40, path + ": outfits: layout"));
  a.code_layout = {lay[0], lay[1], lay[2], lay[3]};
  const CodeLayout& l = a.code_layout;
  if (l.fine_n == 0 || l.fine_off + l.fine_n > a.params.size() || l.coarse_off + l.coarse_n > a.coarse_params.size())
    fail(ErrorCode::kFormat, bad + "the code layout does not fit the networks");
  a.outfits.assign(n, Outfit{});
  for (size_t k = 0; k < n; ++k) {
    if (!j["names"][k].is_string()) fail(ErrorCode::kFormat, bad + "an outfit name is not a string");
    a.outfits[k].name = j["names"][k].get<std::string>();
    try {
      check_outfit_name(a.outfits[k].name, "outfit name");
    } catch (const Error& e) {
      fail(ErrorCode::kFormat, bad + e.what());
    }
    for (size_t i = 0; i < k; ++i)
      if (a.outfits[i].name == a.outfits[k].name) fail(ErrorCode::kFormat, bad + "outfit names repeat");
  }
  const size_t per[4] = {l.fine_n, l.coarse_n, a.coarse_points.size(), a.w_field.size()};
  for (int s = 0; s < 4; ++s) {
    const auto& [tag, member] = kSections[s];
    const std::vector<float> all = r.floats(tag);
    if (all.size() != n * per[s]) fail(ErrorCode::kFormat, bad + "section '" + tag + "' has the wrong size");
    for (float x : all)
      if (!std::isfinite(x)) fail(ErrorCode::kFormat, bad + "section '" + tag + "' holds NaN/Inf");
    for (size_t k = 0; k < n; ++k)
      (a.outfits[k].*member).assign(all.begin() + k * per[s], all.begin() + (k + 1) * per[s]);
  }
  a.outfit = sel;
}

}  // namespace skirt::model
