// lbs_field.hpp: LbsField, the pre-diffused and smoothed LBS weight field of a body (SkiRT §4.1,
// method.md §5): nearest-surface diffusion onto a voxel grid, the Laplacian smoother, and trilinear
// queries in physical coordinates (the L_LBS target). A pure function of (body, grid, smoother
// settings), so build() caches it in a file keyed by a hash of them and reuses it on the next build.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "body/body_model.hpp"
#include "field/field_grid.hpp"
#include "field/smoother.hpp"
#include "runtime/cl.hpp"

namespace skirt {
class Runtime;
class Buffer;
}  // namespace skirt

namespace skirt::field {

struct FieldConfig {
  GridSpec grid;            // default: the reference grid (field_grid.hpp)
  bool smooth = true;       // false: the nearest-surface field only
  SmootherConfig smoother;  // see smoother.hpp
  int threads = 0;          // diffusion threads (0: all OpenMP threads)
  std::string cache_dir;    // "": <runtime cache dir>/field; "off": never read or write the cache
};

struct FieldBuildReport {
  bool from_cache = false;
  std::string cache_path;  // "" when the cache is off
  std::string cache_note;  // why a cached file was not used (missing, damaged, ...), or ""
  double diffusion_seconds = 0.0, smoothing_seconds = 0.0, total_seconds = 0.0;
  SmootherReport smoother;  // empty when loaded from the cache or smooth = false
};

class LbsField {
 public:
  LbsField() = default;

  // Builds the field (or loads it from the cache when a valid file with the same key exists).
  static LbsField build(Runtime& rt, const body::BodyModel& body, const FieldConfig& config = {},
                        FieldBuildReport* report = nullptr);
  // Hex SHA-256 of everything the field depends on (body geometry and weights, grid, smoother settings).
  static std::string cache_key(const body::BodyModel& body, const FieldConfig& config);

  void save(const std::string& path) const;
  // Throws kIo / kFormat / kVersion (see field_file.hpp).
  static LbsField load(const std::string& path);

  // Weights at points in physical coordinates. Layouts: points [3][n_pad] (x, y, z rows), out [J][n_pad].
  void query_host(const float* points, int n, int n_pad, float* out) const;
  // Device version; uploads the field to rt's context on first use.
  void query(Runtime& rt, cl_mem points, int n, int n_pad, cl_mem out) const;

  const GridSpec& grid() const { return grid_; }
  int num_joints() const { return num_joints_; }
  const std::vector<float>& weights() const { return weights_; }  // [J][nz][ny][nx]
  const std::string& key() const { return key_; }
  bool empty() const { return weights_.empty(); }

 private:
  GridSpec grid_;
  int num_joints_ = 0;
  std::vector<float> weights_;
  std::string key_;
  mutable std::shared_ptr<Buffer> device_;  // the field on device_context_
  mutable cl_context device_context_ = nullptr;
};

}  // namespace skirt::field
