// field_grid.cpp: GridSpec validation and derived sizes.
#include "field/field_grid.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"

namespace skirt::field {

float GridSpec::cell_diagonal() const {
  const float a = spacing(0), b = spacing(1), c = spacing(2);
  return std::sqrt(a * a + b * b + c * c);
}

void GridSpec::validate(const char* what) const {
  static const char* kAxis[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const std::string ax = std::string(what) + ": grid axis " + kAxis[k];
    require(
        std::isfinite(lo[k]) && std::isfinite(hi[k]) && lo[k] < hi[k], ErrorCode::kInvalidArgument,
        ax + ": bounds must be finite with lo < hi (got " + std::to_string(lo[k]) + ", " + std::to_string(hi[k]) + ")");
    require(n[k] >= 2 && n[k] <= 4096, ErrorCode::kInvalidArgument,
            ax + ": resolution must be in [2, 4096] (got " + std::to_string(n[k]) + ")");
  }
}

}  // namespace skirt::field
