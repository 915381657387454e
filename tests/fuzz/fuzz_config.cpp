// fuzz_config.cpp: libFuzzer target for the JSON config: io::parse_json, then the text both as a user's
// overrides (model::make_config, as `skirt train --config` does) and as a complete stored config
// (model::config_from_json, as an avatar's config section is read).
#include "fuzz_common.hpp"
#include "io/json_config.hpp"
#include "model/config.hpp"

SKIRT_FUZZ_TARGET(config) {
  skirt_fuzz::guarded([&] {
    const auto j = skirt::io::parse_json(std::string(reinterpret_cast<const char*>(data), size), "fuzz.json");
    skirt_fuzz::guarded([&] { (void)skirt::model::make_config("quick", "skirt", j); });
    skirt_fuzz::guarded([&] { (void)skirt::model::config_from_json(j, "fuzz.json", skirt::ErrorCode::kFormat); });
  });
}
