// tuning.cpp: built-in tuning table, user tuning files (JSON) and their application to CLBlast.
#include "runtime/tuning.hpp"

#include <clblast.h>

#include <mutex>
#include <nlohmann/json.hpp>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "runtime/device.hpp"

namespace skirt {

namespace {

constexpr const char* kTuningFormat = "skirt-tuning-v1";

struct BuiltinRow {
  const char* platform;  // substring of the platform name
  const char* device;    // substring of the device name
  const char* name;
  std::map<std::string, TuningParams> kernels;
};

// PoCL's CPU device ("pthread-<llvm cpu>-<model>"). Xgemm from stack.md (tuned on a 2-vCPU AVX-512
// machine, cm+padM layout); XgemmDirect, Copy, Pad, Transpose and Padtranspose from CLBlast's tuners
// run through `skirt tune` on the same kind of machine. The generic row keeps CLBlast's own for those.
// stack.md's tuned Xgemm (cm+padM layout) and the indirect-GEMM threshold, shared by both PoCL rows.
const TuningParams kPoclXgemm = {{"GEMMK", 0}, {"KREG", 1},   {"KWG", 16},   {"KWI", 2},   {"MDIMA", 16}, {"MDIMC", 8},
                                 {"MWG", 128}, {"NDIMB", 32}, {"NDIMC", 16}, {"NWG", 128}, {"SA", 0},     {"SB", 0},
                                 {"STRM", 1},  {"STRN", 1},   {"VWM", 8},    {"VWN", 4}};
const TuningParams kPoclIndirect = {{"XGEMM_MIN_INDIRECT_SIZE", 128}};

const std::vector<BuiltinRow>& builtin_rows() {
  static const std::vector<BuiltinRow> rows = {
      {"Portable Computing Language",
       "avx512",
       "pocl-cpu-avx512",
       {{"Xgemm", kPoclXgemm},
        {"GemmRoutine", kPoclIndirect},
        // From `skirt tune --fraction 0.002` on a 2-vCPU Xeon (AVX-512), PoCL 3.1, CLBlast 1.5.3.
        {"XgemmDirect",
         {{"KWID", 2},
          {"MDIMAD", 8},
          {"MDIMCD", 32},
          {"NDIMBD", 32},
          {"NDIMCD", 8},
          {"PADA", 1},
          {"PADB", 1},
          {"VWMD", 2},
          {"VWND", 2},
          {"WGD", 64}}},
        {"Copy", {{"COPY_DIMX", 16}, {"COPY_DIMY", 32}, {"COPY_VW", 2}, {"COPY_WPT", 1}}},
        {"Pad", {{"PAD_DIMX", 32}, {"PAD_DIMY", 8}, {"PAD_WPTX", 4}, {"PAD_WPTY", 1}}},
        {"Transpose", {{"TRA_DIM", 8}, {"TRA_PAD", 0}, {"TRA_SHUFFLE", 1}, {"TRA_WPT", 8}}},
        {"Padtranspose", {{"PADTRA_PAD", 1}, {"PADTRA_TILE", 16}, {"PADTRA_WPT", 4}}}}},
      {"Portable Computing Language",
       "pthread",
       "pocl-cpu-generic",
       {{"Xgemm", kPoclXgemm}, {"GemmRoutine", kPoclIndirect}}},
  };
  return rows;
}

std::string device_key(const DeviceInfo& d) {
  return sha256_hex(d.platform_name + "\n" + d.device_name + "\n" + d.driver_version).substr(0, 16);
}

}  // namespace

TuningEntry builtin_tuning(const DeviceInfo& d) {
  for (const auto& r : builtin_rows())
    if (d.platform_name.find(r.platform) != std::string::npos && d.device_name.find(r.device) != std::string::npos)
      return TuningEntry{r.name, "built-in", r.kernels};
  return TuningEntry{"clblast-defaults", "none", {}};
}

std::string tuning_file_path(const std::string& cache_dir, const DeviceInfo& d) {
  return cache_dir + "/tuning/" + device_key(d) + ".json";
}

TuningEntry parse_tuning(const std::vector<unsigned char>& bytes, const std::string& device_name,
                         const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes.begin(), bytes.end());
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorCode::kFormat, source + ": not JSON (" + e.what() + ")");
  }
  auto text = [&](const char* key) {
    const auto it = j.is_object() ? j.find(key) : j.end();
    return it != j.end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  if (text("format") != kTuningFormat)
    fail(ErrorCode::kFormat, source + ": not a skirt tuning file (format " + std::string(kTuningFormat) + ")");
  if (text("device") != device_name) fail(ErrorCode::kFormat, source + ": tuned for another device");
  const auto kernels = j.find("kernels");
  if (kernels == j.end() || !kernels->is_object()) fail(ErrorCode::kFormat, source + ": no kernels object");
  TuningEntry e{device_name, "tuned: " + source, {}};
  for (const auto& [kname, params] : kernels->items()) {
    if (!params.is_object()) fail(ErrorCode::kFormat, source + ": kernel " + kname + ": not an object");
    for (const auto& [p, v] : params.items()) {
      // Only small non-negative integers (a float or 1e300 would be UB to convert).
      if (!v.is_number_unsigned() || v.get<uint64_t>() > (1u << 20))
        fail(ErrorCode::kFormat, source + ": kernel " + kname + ": parameter " + p + " is not a small integer");
      e.kernels[kname][p] = v.get<size_t>();
    }
  }
  return e;
}

TuningEntry resolve_tuning(const std::string& cache_dir, const DeviceInfo& d) {
  if (!cache_dir.empty()) {
    const std::string path = tuning_file_path(cache_dir, d);
    try {
      return parse_tuning(read_file(path, 1 << 20), d.device_name, path);
    } catch (const Error&) {
      // Absent, not a regular file, damaged or foreign: the built-in entry (the file is left for inspection).
    }
  }
  return builtin_tuning(d);
}

void apply_tuning(const DeviceInfo& d, const TuningEntry& e) {
  // CLBlast's OverrideParameters edits a process-wide database cache without a lock: contexts created on
  // several threads at once crashed in it. Serialise every override.
  static std::mutex overrides;
  const std::lock_guard<std::mutex> lock(overrides);
  for (const auto& [kname, params] : e.kernels) {
    std::unordered_map<std::string, size_t> m(params.begin(), params.end());
    const auto s = clblast::OverrideParameters(d.device, kname, clblast::Precision::kSingle, m);
    if (s != clblast::StatusCode::kSuccess)
      fail(ErrorCode::kDevice, "CLBlast rejected the " + kname + " parameters of tuning entry '" + e.name + "' (" +
                                   e.source + "): status " + std::to_string(static_cast<int>(s)));
  }
}

void save_tuning(const std::string& cache_dir, const DeviceInfo& d, const TuningEntry& e) {
  require(!cache_dir.empty(), ErrorCode::kInvalidArgument, "cannot save tuning: the cache folder is off");
  nlohmann::json j;
  j["format"] = kTuningFormat;
  j["device"] = d.device_name;
  j["platform"] = d.platform_name;
  j["driver"] = d.driver_version;
  j["kernels"] = nlohmann::json::object();
  for (const auto& [k, params] : e.kernels)
    for (const auto& [p, v] : params) j["kernels"][k][p] = v;
  if (!make_dirs(cache_dir + "/tuning")) fail(ErrorCode::kIo, "cannot create " + cache_dir + "/tuning");
  write_file_atomic(tuning_file_path(cache_dir, d), j.dump(2) + "\n");
}

TuningParams current_clblast_params(const DeviceInfo& d, const std::string& kernel) {
  std::unordered_map<std::string, size_t> m;
  const auto s = clblast::RetrieveParameters(d.device, kernel, clblast::Precision::kSingle, m);
  if (s != clblast::StatusCode::kSuccess)
    fail(ErrorCode::kDevice,
         "CLBlast RetrieveParameters(" + kernel + ") failed: " + std::to_string(static_cast<int>(s)));
  return TuningParams(m.begin(), m.end());
}

}  // namespace skirt
