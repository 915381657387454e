// field_grid.hpp: GridSpec, the axis-aligned voxel grid of the LBS field. Voxel centres sit on
// linspace(lo, hi, n) per axis (the reference's align_corners=True convention); arrays over the grid
// are laid out x fastest: index = (z * ny + y) * nx + x, and per-joint fields channel-first [J][nz][ny][nx].
#pragma once

#include <array>
#include <cstddef>

namespace skirt::field {

// The reference's grid: x, y in [-1, 1] at 128 voxels, z in [-0.4, 0.4] at 51 (metres).
constexpr int kReferenceResXY = 128, kReferenceResZ = 51;
constexpr float kReferenceXYExtent = 1.f, kReferenceZExtent = 0.4f;

struct GridSpec {
  // Physical bounds (metres), x y z.
  std::array<float, 3> lo{-kReferenceXYExtent, -kReferenceXYExtent, -kReferenceZExtent};
  std::array<float, 3> hi{kReferenceXYExtent, kReferenceXYExtent, kReferenceZExtent};
  std::array<int, 3> n{kReferenceResXY, kReferenceResXY, kReferenceResZ};  // voxels per axis (each >= 2)

  size_t voxels() const { return static_cast<size_t>(n[0]) * n[1] * n[2]; }
  float spacing(int axis) const { return (hi[axis] - lo[axis]) / static_cast<float>(n[axis] - 1); }
  float coord(int axis, int i) const { return lo[axis] + spacing(axis) * static_cast<float>(i); }
  size_t index(int x, int y, int z) const { return (static_cast<size_t>(z) * n[1] + y) * n[0] + x; }
  // Length of a voxel-cell diagonal (metres).
  float cell_diagonal() const;
  // Throws kInvalidArgument when a bound is not finite, lo >= hi, or n < 2.
  void validate(const char* what) const;
};

}  // namespace skirt::field
