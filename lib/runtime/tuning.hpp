// tuning.hpp: the GEMM tuning database. CLBlast's built-in parameters run at 9-15 GFLOP/s on PoCL;
// tuned ones at 130-150 (stack.md). skirt ships a small table (platform -> device -> parameters for
// Xgemm, XgemmDirect, Copy, Pad, Transpose, Padtranspose, GemmRoutine) and reads a user tuning file
// written by `skirt tune` from the cache folder, which wins over the built-in entry.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace skirt {

struct DeviceInfo;

using TuningParams = std::map<std::string, size_t>;

struct TuningEntry {
  std::string name;                             // which entry: e.g. "pocl-cpu-avx512" or the tuned file's device name
  std::string source;                           // "built-in", "tuned: <path>", or "none" (CLBlast's own defaults)
  std::map<std::string, TuningParams> kernels;  // CLBlast kernel name -> parameters
};

// The built-in entry that matches the device (source "none" and no kernels when nothing matches).
TuningEntry builtin_tuning(const DeviceInfo& device);

// Path of the user tuning file for this device inside cache_dir (keyed by a hash of the device).
std::string tuning_file_path(const std::string& cache_dir, const DeviceInfo& device);

// A user tuning file's bytes as an entry for the device named device_name (`source` names the file in
// errors). Throws kFormat when the bytes are not a skirt tuning file, are for another device, or hold a
// parameter that is not a small non-negative integer.
TuningEntry parse_tuning(const std::vector<unsigned char>& bytes, const std::string& device_name,
                         const std::string& source);

// The tuning to use: the user file when present and valid, else the built-in entry.
TuningEntry resolve_tuning(const std::string& cache_dir, const DeviceInfo& device);

// Applies every kernel's parameters with clblast::OverrideParameters. Throws kDevice on rejection.
void apply_tuning(const DeviceInfo& device, const TuningEntry& entry);

// Writes entry as the user tuning file for the device (atomic).
void save_tuning(const std::string& cache_dir, const DeviceInfo& device, const TuningEntry& entry);

// Reads CLBlast's current parameters for a kernel (what is in force now).
TuningParams current_clblast_params(const DeviceInfo& device, const std::string& kernel);

}  // namespace skirt
