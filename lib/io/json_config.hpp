// json_config.hpp: JSON configuration files over nlohmann::json: loading with errors that name the file,
// line and column, and merging user overrides into a defaults document that rejects unknown keys.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "base/error.hpp"

namespace skirt::io {

using json = nlohmann::json;

// The deepest nesting of arrays and objects parse_json accepts (json values are copied, compared and
// printed recursively, so a file of 10^5 '[' would overflow the stack).
constexpr int kMaxJsonDepth = 256;

// Reads and parses a JSON file (// and /* */ comments allowed). Throws kIo if unreadable and kFormat
// ("train.json line 4, column 12: ...") for a syntax error, a number out of range (1e999) or nesting
// deeper than kMaxJsonDepth.
json load_json(const std::string& path);
// Parses JSON text; `where` names it in errors. `code` is the status of a malformed text (kFormat for a
// file, kInvalidArgument for a caller's string).
json parse_json(const std::string& text, const std::string& where, ErrorCode code = ErrorCode::kFormat);

// Checked reads of one JSON value: a value of another type, outside [lo, hi] or (for json_int) with a
// fraction throws Error(code) naming `what` ("subject.json: body_model.joints must be an integer in
// [1, 200], got 22.5"), so no conversion is ever undefined (1e300 into an int).
long long json_int(const json& v, long long lo, long long hi, const std::string& what,
                   ErrorCode code = ErrorCode::kFormat);
double json_number(const json& v, double lo, double hi, const std::string& what, ErrorCode code = ErrorCode::kFormat);
// The float value of json_number, for ranges that fit a float.
inline float json_float(const json& v, double lo, double hi, const std::string& what,
                        ErrorCode code = ErrorCode::kFormat) {
  return static_cast<float>(json_number(v, lo, hi, what, code));
}
// The string at `v`, else Error(code) naming `what`.
std::string json_string(const json& v, const std::string& what, ErrorCode code = ErrorCode::kFormat);

// Copies every key of `overrides` into `base`, recursing into objects. A key that `base` lacks throws
// kInvalidArgument listing the valid keys at that level ("train.json: unknown key 'optim.lrr' (valid: beta1,
// lr, steps)"); so does a value whose type differs from the default's (numbers of any kind are
// interchangeable, and a null default accepts anything). Arrays are replaced whole.
void merge_overrides(json& base, const json& overrides, const std::string& where);

}  // namespace skirt::io
