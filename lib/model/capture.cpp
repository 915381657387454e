// capture.cpp: validation of training/evaluation captures.
#include "model/capture.hpp"

#include <cmath>

#include "base/error.hpp"

namespace skirt::model {

void validate_capture(const Capture& c, const char* what) {
  const std::string w(what);
  require(c.body.num_vertices > 0 && c.body.num_joints > 0, ErrorCode::kInvalidArgument,
          w + ": the body model is empty");
  require(!c.frames.empty(), ErrorCode::kInvalidSize, w + ": no frames");
  const size_t J = static_cast<size_t>(c.body.num_joints);
  for (const auto& f : c.frames) {
    const std::string id = w + ": frame '" + f.name + "'";
    require(f.scan_points.size() >= 3 * 16 && f.scan_points.size() % 3 == 0, ErrorCode::kInvalidSize,
            id + ": needs at least 16 scan points (x y z each)");
    require(f.scan_normals.size() == f.scan_points.size(), ErrorCode::kInvalidSize,
            id + ": scan normals and points differ in count");
    require(f.pose.size() == 3 * J, ErrorCode::kInvalidSize,
            id + ": pose has " + std::to_string(f.pose.size()) + " values, the body needs " + std::to_string(3 * J));
    require(f.trans.empty() || f.trans.size() == 3, ErrorCode::kInvalidSize, id + ": trans must have 3 values");
    for (float v : f.pose) require(std::isfinite(v), ErrorCode::kInvalidValue, id + ": pose contains NaN/Inf");
    for (float v : f.trans) require(std::isfinite(v), ErrorCode::kInvalidValue, id + ": trans contains NaN/Inf");
    for (float v : f.scan_points) require(std::isfinite(v), ErrorCode::kInvalidValue, id + ": scan contains NaN/Inf");
  }
}

}  // namespace skirt::model
