// poisson_splat.cpp: the grid inputs of the Poisson reconstruction: input checks and the fitted grid,
// the trilinear splat (its non-zero voxels summed on the host, scattered into the grid on the device) and
// the relaxation's right-hand side (device launches of kernels/mesh_poisson.cl and plain C++ references).
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "base/error.hpp"
#include "mesh/poisson.hpp"
#include "mesh/poisson_device.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::mesh {

field::GridSpec poisson_fine_grid(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                  int* level_count) {
  require(n >= 4, ErrorCode::kInvalidArgument, "poisson: need at least 4 points, got " + std::to_string(n));
  require(xyz != nullptr, ErrorCode::kInvalidArgument, "poisson: no point positions");
  require(normals != nullptr, ErrorCode::kInvalidArgument,
          "poisson: the points have no normals (oriented points are required; estimate normals first)");
  require(std::isfinite(cfg.cell) && (cfg.cell > 0.f || cfg.resolution > 0), ErrorCode::kInvalidArgument,
          "poisson: cell must be finite and > 0 (or resolution > 0)");
  require(cfg.resolution >= 0 && cfg.resolution <= 4096, ErrorCode::kInvalidArgument,
          "poisson: resolution must be in [0, 4096]");
  require(std::isfinite(cfg.screening) && cfg.screening >= 0.f, ErrorCode::kInvalidArgument,
          "poisson: screening must be finite and >= 0");
  require(cfg.margin >= 3 && cfg.margin <= 64, ErrorCode::kInvalidArgument, "poisson: margin must be in [3, 64]");
  require(cfg.levels >= 0 && cfg.levels <= 8, ErrorCode::kInvalidArgument, "poisson: levels must be in [0, 8]");
  require(std::isfinite(cfg.tolerance) && cfg.tolerance >= 0.f && cfg.max_passes >= 1 && cfg.check_every >= 1 &&
              std::isfinite(cfg.residual_tolerance) && cfg.residual_tolerance >= 0.f && cfg.max_cycles >= 1 &&
              cfg.smooth_passes >= 1,
          ErrorCode::kInvalidArgument,
          "poisson: tolerance, residual_tolerance >= 0, max_passes, check_every, max_cycles, smooth_passes >= 1 "
          "required");
  require(std::isfinite(cfg.trim) && cfg.trim >= 0.f && cfg.trim < 1.f, ErrorCode::kInvalidArgument,
          "poisson: trim must be in [0, 1)");
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t i = 0; i < n; ++i) {
    const float* p = xyz + 3 * i;
    const float* q = normals + 3 * i;
    for (int k = 0; k < 3; ++k)
      require(std::isfinite(p[k]) && std::isfinite(q[k]), ErrorCode::kInvalidValue,
              "poisson: point " + std::to_string(i) + " has a non-finite position or normal");
    const float len2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2];
    require(len2 > 1e-12f, ErrorCode::kInvalidArgument, "poisson: point " + std::to_string(i) + " has a zero normal");
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  }
  const float ext = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  require(ext > 0.f, ErrorCode::kInvalidArgument, "poisson: all points are equal (the cloud has no extent)");
  const float h = cfg.resolution > 0 ? ext / static_cast<float>(cfg.resolution) : cfg.cell;
  int cells[3];
  for (int k = 0; k < 3; ++k)
    cells[k] = std::max(static_cast<int>(std::ceil((hi[k] - lo[k]) / h - 1e-4f)), 0) + 2 * cfg.margin;
  int levels = cfg.levels;
  if (levels == 0) {
    const int longest = std::max({cells[0], cells[1], cells[2]});
    levels = 1;
    while (levels < 8 && (longest >> (levels - 1)) > 16) ++levels;
    // Every axis of the coarsest grid keeps at least 8 cells, twice the 124-neighbour stencil's width: on
    // coarser ones the replicated border dominates the stencil and the V-cycles stop converging (on a
    // person at 5 mm, a 6x12x6 coarsest grid diverges, 11x23x11 converges by ~10x per cycle). Rounding
    // the counts up then adds at most an eighth.
    const int shortest = std::min({cells[0], cells[1], cells[2]});
    while (levels > 1 && shortest < (8 << (levels - 1))) --levels;
  }
  if (level_count) *level_count = levels;
  const int unit = 1 << (levels - 1);  // cells per axis are multiples of it, so the coarser grids nest
  field::GridSpec g;
  double voxels = 1.0;
  for (int k = 0; k < 3; ++k) {
    g.n[k] = (cells[k] + unit - 1) / unit * unit + 1;
    voxels *= g.n[k];
    const float c = 0.5f * (lo[k] + hi[k]), half = 0.5f * h * static_cast<float>(g.n[k] - 1);
    g.lo[k] = c - half;
    g.hi[k] = c + half;
  }
  require(voxels <= static_cast<double>(cfg.max_voxels), ErrorCode::kInvalidArgument,
          "poisson: a " + std::to_string(g.n[0]) + "x" + std::to_string(g.n[1]) + "x" + std::to_string(g.n[2]) +
              " grid exceeds max_voxels (" + std::to_string(cfg.max_voxels) + "): use a larger cell");
  return g;
}

namespace {
// The 8 trilinear corners of point i: voxel indices and weights (its cell clamped into the grid).
void corners(const field::GridSpec& g, const float* p, size_t idx[8], float w[8]) {
  const int m[3] = {g.n[0] - 1, g.n[1] - 1, g.n[2] - 1};
  float u[3];
  int c[3];
  for (int k = 0; k < 3; ++k) {
    u[k] = (p[k] - g.lo[k]) * (1.f / g.spacing(k));
    c[k] = std::clamp(static_cast<int>(std::floor(u[k])), 0, m[k] - 1);
  }
  for (int corner = 0; corner < 8; ++corner) {
    int v[3];
    float wc = 1.f;
    for (int k = 0; k < 3; ++k) {
      v[k] = c[k] + ((corner >> k) & 1);
      wc *= std::max(1.f - std::fabs(u[k] - static_cast<float>(v[k])), 0.f);
    }
    idx[corner] = g.index(v[0], v[1], v[2]);
    w[corner] = wc;
  }
}

void unit_normal(const float* q, float* out) {
  const float inv = 1.f / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
  for (int k = 0; k < 3; ++k) out[k] = q[k] * inv;
}
}  // namespace

SplatEntries splat_entries(const field::GridSpec& g, const float* xyz, const float* normals, size_t n) {
  // (voxel, point * 8 + corner) pairs, sorted: each voxel's sum then runs in point order (deterministic).
  std::vector<std::pair<size_t, uint32_t>> pairs(8 * n);
  std::vector<float> weight(8 * n);
  std::vector<size_t> cells(n);
  const int cx = g.n[0] - 1, cy = g.n[1] - 1, cz = g.n[2] - 1;
  for (size_t i = 0; i < n; ++i) {
    size_t idx[8];
    corners(g, xyz + 3 * i, idx, weight.data() + 8 * i);
    for (int c = 0; c < 8; ++c) pairs[8 * i + c] = {idx[c], static_cast<uint32_t>(8 * i + c)};
    int c3[3];
    const int m[3] = {cx, cy, cz};
    for (int k = 0; k < 3; ++k)
      c3[k] = std::clamp(static_cast<int>(std::floor((xyz[3 * i + k] - g.lo[k]) / g.spacing(k))), 0, m[k] - 1);
    cells[i] = (static_cast<size_t>(c3[2]) * cy + c3[1]) * cx + c3[0];
  }
  std::sort(pairs.begin(), pairs.end());
  SplatEntries e;
  for (size_t k = 0; k < pairs.size(); ++k) {
    if (k == 0 || pairs[k].first != pairs[k - 1].first) {
      e.voxel.push_back(static_cast<uint32_t>(pairs[k].first));
      e.value.insert(e.value.end(), 4, 0.f);
    }
    const uint32_t pc = pairs[k].second;
    const float w = weight[pc];
    float nrm[3];
    unit_normal(normals + 3 * (pc / 8), nrm);
    float* d = e.value.data() + e.value.size() - 4;
    for (int c = 0; c < 3; ++c) d[c] += w * nrm[c];
    d[3] += w;
  }
  std::sort(cells.begin(), cells.end());
  e.occupied = static_cast<int>(std::unique(cells.begin(), cells.end()) - cells.begin());
  return e;
}

std::vector<float> splat_host(const field::GridSpec& g, const float* xyz, const float* normals, size_t n) {
  const size_t nvox = g.voxels();
  std::vector<float> out(4 * nvox, 0.f);
  for (size_t i = 0; i < n; ++i) {
    size_t idx[8];
    float w[8], nrm[3];
    corners(g, xyz + 3 * i, idx, w);
    unit_normal(normals + 3 * i, nrm);
    for (int c = 0; c < 8; ++c) {
      for (int k = 0; k < 3; ++k) out[k * nvox + idx[c]] += w[c] * nrm[k];
      out[3 * nvox + idx[c]] += w[c];
    }
  }
  return out;
}

void poisson_rhs_host(const field::GridSpec& g, const std::vector<float>& splat, float lap_scale, float screen,
                      std::vector<float>& anchor, std::vector<float>& keep) {
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  const size_t nvox = g.voxels();
  anchor.resize(nvox);
  keep.resize(nvox);
  const float is[3] = {1.f / g.spacing(0), 1.f / g.spacing(1), 1.f / g.spacing(2)};
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const int c[3] = {x, y, z};
        float div = 0.f;
        for (int k = 0; k < 3; ++k) {
          int a[3] = {x, y, z}, b[3] = {x, y, z};
          a[k] = std::max(c[k] - 1, 0);
          b[k] = std::min(c[k] + 1, g.n[k] - 1);
          div += (splat[k * nvox + g.index(b[0], b[1], b[2])] - splat[k * nvox + g.index(a[0], a[1], a[2])]) * is[k] /
                 static_cast<float>(b[k] - a[k]);
        }
        const size_t v = g.index(x, y, z);
        const float kv = 1.f / (1.f + screen * splat[3 * nvox + v]);
        keep[v] = kv;
        anchor[v] = -kv * lap_scale * div;
      }
}

Buffer splat_device_buffer(Runtime& rt, const field::GridSpec& g, const SplatEntries& e) {
  const size_t nvox = g.voxels();
  Buffer out(rt, 4 * nvox * sizeof(float));
  out.fill(rt, 0.f);
  const int count = static_cast<int>(e.voxel.size());
  if (count == 0) return out;
  Buffer vox(rt, e.voxel.size() * sizeof(uint32_t));
  vox.write(rt, e.voxel.data(), e.voxel.size() * sizeof(uint32_t));
  Buffer val = Buffer::from(rt, e.value);
  cl_kernel k = rt.kernel("mesh_poisson", "skirt_mesh_splat_scatter");
  set_args(k, vox, val, count, static_cast<cl_uint>(nvox), out);
  launch1d(rt, k, static_cast<size_t>(count), 64);
  return out;
}

std::vector<float> splat_device(Runtime& rt, const field::GridSpec& g, const SplatEntries& e) {
  return splat_device_buffer(rt, g, e).to_vector(rt);
}

void poisson_rhs_device(Runtime& rt, const field::GridSpec& g, const Buffer& splat, float lap_scale, float screen,
                        Buffer& anchor_padded, Buffer& keep_padded) {
  const size_t npad = static_cast<size_t>(g.n[0] + 4) * g.n[1] * g.n[2];
  anchor_padded = Buffer(rt, npad * sizeof(float));
  keep_padded = Buffer(rt, npad * sizeof(float));
  cl_kernel k = rt.kernel("mesh_poisson", "skirt_mesh_rhs");
  set_args(k, splat, g.n[0], g.n[1], g.n[2], 1.f / g.spacing(0), 1.f / g.spacing(1), 1.f / g.spacing(2), lap_scale,
           screen, anchor_padded, keep_padded);
  launch3d(rt, k, {round_up(g.n[0] + 4, 16), round_up(g.n[1], 4), size_t(g.n[2])}, {16, 4, 1});
}

}  // namespace skirt::mesh
