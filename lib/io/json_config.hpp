// json_config.hpp: JSON configuration files over nlohmann::json: loading with errors that name the file,
// line and column, and merging user overrides into a defaults document that rejects unknown keys.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace skirt::io {

using json = nlohmann::json;

// Reads and parses a JSON file (// and /* */ comments allowed). Throws kIo if unreadable and kFormat
// ("train.json line 4, column 12: ...") for a syntax error.
json load_json(const std::string& path);
// Parses JSON text; `where` names it in errors.
json parse_json(const std::string& text, const std::string& where);

// Copies every key of `overrides` into `base`, recursing into objects. A key that `base` lacks throws
// kInvalidArgument listing the valid keys at that level ("train.json: unknown key 'optim.lrr' (valid: beta1,
// lr, steps)"); so does a value whose type differs from the default's (numbers of any kind are
// interchangeable, and a null default accepts anything). Arrays are replaced whole.
void merge_overrides(json& base, const json& overrides, const std::string& where);

}  // namespace skirt::io
