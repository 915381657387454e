// field_query.cpp: host and device trilinear queries (the device kernel is kernels/field_query.cl;
// both use the same clamping and the same lerp formula a + (b - a) t, so they agree to rounding).
#include "field/field_query.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::field {
namespace {

inline float lerp(float a, float b, float t) { return a + (b - a) * t; }

// Cell index and fraction along one axis, with border clamping (fmax/fmin map NaN to the low side).
inline void locate(float p, float lo, float inv_h, int n, int& i0, float& f) {
  const float u = std::fmin(std::fmax((p - lo) * inv_h, 0.f), static_cast<float>(n - 1));
  i0 = std::min(static_cast<int>(std::floor(u)), n - 2);
  f = u - static_cast<float>(i0);
}

void check_query(const GridSpec& grid, int num_joints, int n, int n_pad, const char* who) {
  grid.validate(who);
  require(num_joints > 0, ErrorCode::kInvalidArgument, std::string(who) + ": num_joints must be positive");
  require(
      n >= 0 && n_pad >= n, ErrorCode::kInvalidSize,
      std::string(who) + ": need 0 <= n <= n_pad (n=" + std::to_string(n) + ", n_pad=" + std::to_string(n_pad) + ")");
}

}  // namespace

void query_field_host(const GridSpec& grid, int num_joints, const float* field, const float* points, int n, int n_pad,
                      float* out) {
  check_query(grid, num_joints, n, n_pad, "query_field_host");
  const int nx = grid.n[0], ny = grid.n[1], nz = grid.n[2];
  const size_t plane = static_cast<size_t>(nx) * ny, nvox = plane * nz;
  const float ihx = 1.f / grid.spacing(0), ihy = 1.f / grid.spacing(1), ihz = 1.f / grid.spacing(2);
  for (int i = 0; i < n; ++i) {
    int ix, iy, iz;
    float fx, fy, fz;
    locate(points[i], grid.lo[0], ihx, nx, ix, fx);
    locate(points[n_pad + i], grid.lo[1], ihy, ny, iy, fy);
    locate(points[2 * static_cast<size_t>(n_pad) + i], grid.lo[2], ihz, nz, iz, fz);
    const size_t b = iz * plane + static_cast<size_t>(iy) * nx + ix;
    float sum = 0.f;
    for (int j = 0; j < num_joints; ++j) {
      const float* f = field + j * nvox + b;
      const float c00 = lerp(f[0], f[1], fx), c10 = lerp(f[nx], f[nx + 1], fx);
      const float c01 = lerp(f[plane], f[plane + 1], fx), c11 = lerp(f[plane + nx], f[plane + nx + 1], fx);
      const float val = std::fmax(lerp(lerp(c00, c10, fy), lerp(c01, c11, fy), fz), 0.f);
      out[static_cast<size_t>(j) * n_pad + i] = val;
      sum += val;
    }
    for (int j = 0; j < num_joints; ++j) {
      float& o = out[static_cast<size_t>(j) * n_pad + i];
      o = sum > 0.f ? o * (1.f / sum) : 1.f / static_cast<float>(num_joints);
    }
  }
}

void query_field_device(Runtime& rt, const GridSpec& grid, int num_joints, cl_mem field, cl_mem points, int n,
                        int n_pad, cl_mem out) {
  check_query(grid, num_joints, n, n_pad, "query_field_device");
  if (n == 0) return;
  cl_kernel k = rt.kernel("field_query", "skirt_field_query");
  set_args(k, points, n, n_pad, field, num_joints, grid.n[0], grid.n[1], grid.n[2], grid.lo[0], grid.lo[1], grid.lo[2],
           1.f / grid.spacing(0), 1.f / grid.spacing(1), 1.f / grid.spacing(2), out);
  launch1d(rt, k, static_cast<size_t>(n), 64);
}

std::vector<float> resample_field_host(const GridSpec& src, int num_joints, const std::vector<float>& field,
                                       const GridSpec& dst) {
  require(field.size() == src.voxels() * num_joints, ErrorCode::kInvalidSize, "resample_field_host: field size");
  const int nx = dst.n[0];
  std::vector<float> pts(3 * static_cast<size_t>(nx)), row(static_cast<size_t>(num_joints) * nx);
  std::vector<float> out(dst.voxels() * num_joints);
  for (int z = 0; z < dst.n[2]; ++z) {
    for (int y = 0; y < dst.n[1]; ++y) {
      for (int x = 0; x < nx; ++x) {
        pts[x] = dst.coord(0, x);
        pts[nx + x] = dst.coord(1, y);
        pts[2 * nx + x] = dst.coord(2, z);
      }
      query_field_host(src, num_joints, field.data(), pts.data(), nx, nx, row.data());
      for (int j = 0; j < num_joints; ++j) {
        std::copy(row.begin() + static_cast<size_t>(j) * nx, row.begin() + static_cast<size_t>(j + 1) * nx,
                  out.begin() + j * dst.voxels() + dst.index(0, y, z));
      }
    }
  }
  return out;
}

}  // namespace skirt::field
