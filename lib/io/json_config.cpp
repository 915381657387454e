// json_config.cpp: JSON loading with line/column errors, and strict recursive override merging.
#include "io/json_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt::io {
namespace {

// "a number", "an object", ...
std::string type_name(const json& v) {
  const std::string t = v.is_number() ? "number" : v.type_name();
  return (t == "object" || t == "array" ? "an " : "a ") + t;
}

bool compatible(const json& base, const json& value) {
  if (base.is_null()) return true;
  if (base.is_number()) return value.is_number();
  return base.type() == value.type();
}

void merge(json& base, const json& overrides, const std::string& prefix, const std::string& where) {
  for (auto it = overrides.begin(); it != overrides.end(); ++it) {
    const std::string key = prefix + it.key();
    auto found = base.find(it.key());
    if (found == base.end()) {
      std::vector<std::string> valid;
      for (auto b = base.begin(); b != base.end(); ++b) valid.push_back(b.key());
      std::sort(valid.begin(), valid.end());
      std::string list;
      for (const std::string& v : valid) list += (list.empty() ? "" : ", ") + v;
      fail(ErrorCode::kInvalidArgument,
           where + ": unknown key '" + key + "' (valid" +
               (prefix.empty() ? "" : " in '" + prefix.substr(0, prefix.size() - 1) + "'") + ": " +
               (list.empty() ? "none" : list) + ")");
    }
    if (!compatible(*found, it.value())) {
      fail(ErrorCode::kInvalidArgument, where + ": key '" + key + "' must be " + type_name(*found) + ", got " +
                                            type_name(it.value()) + " (" + it.value().dump() + ")");
    }
    if (found->is_object()) {
      merge(*found, it.value(), key + ".", where);
    } else {
      *found = it.value();
    }
  }
}

std::string shown(const json& v) {
  std::string s = v.dump();
  return s.size() > 40 ? s.substr(0, 40) + "..." : s;
}

}  // namespace

long long json_int(const json& v, long long lo, long long hi, const std::string& what, ErrorCode code) {
  const std::string want = " must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (hi >= 0 && u <= static_cast<uint64_t>(hi) && static_cast<long long>(u) >= lo) return static_cast<long long>(u);
  } else if (v.is_number_integer()) {
    const int64_t n = v.get<int64_t>();
    if (n >= lo && n <= hi) return n;
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    // A float with an integral value in range is accepted (2.0); 22.5 and 1e300 are not.
    if (std::isfinite(d) && d == std::floor(d) && std::fabs(d) < 0x1p62 && d >= static_cast<double>(lo) &&
        d <= static_cast<double>(hi))
      return static_cast<long long>(d);
  }
  fail(code, what + want + ", got " + shown(v));
}

double json_number(const json& v, double lo, double hi, const std::string& what, ErrorCode code) {
  if (v.is_number()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d >= lo && d <= hi) return d;
  }
  std::ostringstream os;
  os << what << " must be a number in [" << lo << ", " << hi << "], got " << shown(v);
  fail(code, os.str());
}

std::string json_string(const json& v, const std::string& what, ErrorCode code) {
  if (!v.is_string()) fail(code, what + " must be a string, got " + shown(v));
  return v.get<std::string>();
}

json parse_json(const std::string& text, const std::string& where, ErrorCode code) {
  json out;
  // Copying, comparing and printing a json value recurse per level: bound the nesting at parse time.
  // depth counts the containers around the one being opened: at most kMaxJsonDepth levels in all.
  const json::parser_callback_t depth_guard = [&](int depth, json::parse_event_t event, json&) {
    const bool opens = event == json::parse_event_t::object_start || event == json::parse_event_t::array_start;
    if (opens && depth >= kMaxJsonDepth)
      fail(code, where + ": nested deeper than " + std::to_string(kMaxJsonDepth) + " levels of arrays or objects");
    return true;
  };
  try {
    out = json::parse(text, depth_guard, /*allow_exceptions=*/true, /*ignore_comments=*/true);
  } catch (const json::parse_error& e) {
    // e.byte is the 1-based offset just past the offending character; turn it into line and column.
    const size_t at = std::min(text.size(), e.byte > 0 ? static_cast<size_t>(e.byte - 1) : size_t(0));
    size_t line = 1, col = 1;
    for (size_t i = 0; i < at; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    // nlohmann prefixes "[json.exception.parse_error.101] parse error at line 1, column 2: "; keep the reason.
    const size_t colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    fail(code, where + " line " + std::to_string(line) + ", column " + std::to_string(col) + ": " + what);
  } catch (const json::exception& e) {
    // A number that does not fit a double (1e999, out_of_range.406): nlohmann gives no position.
    std::string what = e.what();
    const size_t close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
    fail(code, where + ": " + what + " (out of range)");
  }
  return out;
}

json load_json(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_json(std::string(bytes.begin(), bytes.end()), path);
}

void merge_overrides(json& base, const json& overrides, const std::string& where) {
  if (!base.is_object()) fail(ErrorCode::kInvalidArgument, where + ": defaults are not a JSON object");
  if (!overrides.is_object()) {
    fail(ErrorCode::kInvalidArgument, where + ": overrides must be a JSON object, got " + type_name(overrides));
  }
  json merged = base;  // merge into a copy so a rejected key leaves `base` untouched
  merge(merged, overrides, "", where);
  base = std::move(merged);
}

}  // namespace skirt::io
