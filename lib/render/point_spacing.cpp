// point_spacing.cpp: nearest-neighbour spacing estimate on a host uniform grid (counting sort by cell,
// exact search in growing rings of cells), for the renderer's splat radius.
#include "render/point_spacing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "base/error.hpp"
#include "render/vec3.hpp"

namespace skirt::render {

namespace {

uint64_t mix64(uint64_t x) {  // splitmix64 finaliser
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

uint64_t hash_point(const float* p) {
  uint32_t b[3];
  std::memcpy(b, p, sizeof(b));
  return mix64(b[0] ^ mix64(b[1] ^ mix64(b[2] + 0x9e3779b97f4a7c15ull)));
}

struct Grid {
  Vec3 lo{};
  float h = 0.f;
  int dims[3] = {1, 1, 1};
  std::vector<uint32_t> start;  // cells + 1 offsets into xyz
  std::vector<float> xyz;       // points sorted by cell

  int cell_coord(float v, int axis) const {
    const int c = static_cast<int>((v - lo[axis]) / h);
    return std::clamp(c, 0, dims[axis] - 1);
  }
  size_t cell_index(int x, int y, int z) const { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; }
};

// About 2 cbrt(m) cells along the longest axis: a surface sample then has a few dozen points in each
// occupied cell and its nearest neighbour almost always in the 27 cells around a query.
Grid build_grid(const std::vector<float>& pts) {
  const size_t m = pts.size() / 3;
  Grid g;
  Vec3 hi;
  for (int k = 0; k < 3; ++k) g.lo[k] = hi[k] = pts[k];
  for (size_t i = 1; i < m; ++i) {
    for (int k = 0; k < 3; ++k) {
      g.lo[k] = std::min(g.lo[k], pts[3 * i + k]);
      hi[k] = std::max(hi[k], pts[3 * i + k]);
    }
  }
  const float longest = std::max({hi[0] - g.lo[0], hi[1] - g.lo[1], hi[2] - g.lo[2]});
  const int per_axis = std::max(1, static_cast<int>(std::lround(2.0 * std::cbrt(static_cast<double>(m)))));
  g.h = longest / static_cast<float>(per_axis);
  for (int k = 0; k < 3; ++k) {
    g.dims[k] = std::clamp(static_cast<int>((hi[k] - g.lo[k]) / g.h) + 1, 1, per_axis + 1);
  }
  const size_t cells = static_cast<size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  std::vector<uint32_t> cell_of(m);
  g.start.assign(cells + 1, 0);
  for (size_t i = 0; i < m; ++i) {
    const float* p = &pts[3 * i];
    cell_of[i] =
        static_cast<uint32_t>(g.cell_index(g.cell_coord(p[0], 0), g.cell_coord(p[1], 1), g.cell_coord(p[2], 2)));
    ++g.start[cell_of[i] + 1];
  }
  for (size_t c = 0; c < cells; ++c) g.start[c + 1] += g.start[c];
  std::vector<uint32_t> fill(g.start.begin(), g.start.end() - 1);
  g.xyz.resize(pts.size());
  for (size_t i = 0; i < m; ++i) std::memcpy(&g.xyz[3 * size_t(fill[cell_of[i]]++)], &pts[3 * i], 12);
  return g;
}

// Distance from q to its nearest grid point at a non-zero distance, or NaN if every point coincides
// with q. Rings of cells at Chebyshev distance r are searched until the best distance is below r * h,
// the least distance of anything in ring r + 1.
float nearest_distance(const Grid& g, const float* q) {
  const int c[3] = {g.cell_coord(q[0], 0), g.cell_coord(q[1], 1), g.cell_coord(q[2], 2)};
  const int max_ring = std::max({g.dims[0], g.dims[1], g.dims[2]});
  float best = std::numeric_limits<float>::infinity();
  for (int r = 0; r <= max_ring; ++r) {
    for (int z = std::max(0, c[2] - r); z <= std::min(g.dims[2] - 1, c[2] + r); ++z) {
      for (int y = std::max(0, c[1] - r); y <= std::min(g.dims[1] - 1, c[1] + r); ++y) {
        const bool inner = std::abs(z - c[2]) < r && std::abs(y - c[1]) < r;
        // On inner rows only the two end cells of the x range belong to ring r.
        const int step = inner ? std::max(1, 2 * r) : 1;
        for (int x = c[0] - r; x <= c[0] + r; x += step) {
          if (x < 0 || x >= g.dims[0]) continue;
          const size_t cell = g.cell_index(x, y, z);
          for (uint32_t j = g.start[cell]; j < g.start[cell + 1]; ++j) {
            const float* p = &g.xyz[3 * size_t(j)];
            const float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
            const float d2 = dx * dx + dy * dy + dz * dz;
            if (d2 > 0.f && d2 < best) best = d2;
          }
        }
      }
    }
    const float bound = static_cast<float>(r) * g.h;
    if (best <= bound * bound) break;
  }
  return std::isfinite(best) ? std::sqrt(best) : std::numeric_limits<float>::quiet_NaN();
}

}  // namespace

float estimate_point_spacing(const float* xyz, size_t n, size_t sample) {
  require(xyz != nullptr || n == 0, ErrorCode::kInvalidArgument, "estimate_point_spacing: xyz is null");
  std::vector<float> pts;
  pts.reserve(3 * n);
  for (size_t i = 0; i < n; ++i) {
    if (finite3(xyz + 3 * i)) pts.insert(pts.end(), xyz + 3 * i, xyz + 3 * i + 3);
  }
  const size_t m = pts.size() / 3;
  if (m < 2) return 0.f;
  const Grid g = build_grid(pts);
  if (!(g.h > 0.f)) return 0.f;  // all points coincide

  // The sample depends on coordinates only, so permuting the points does not change the estimate.
  std::vector<uint32_t> queries;
  const size_t target = std::max<size_t>(sample, 1);
  for (size_t i = 0; i < m; ++i) {
    if (m <= 2 * target || hash_point(&pts[3 * i]) % m < target) queries.push_back(static_cast<uint32_t>(i));
  }
  std::vector<float> d(queries.size());
  const long nq = static_cast<long>(queries.size());
#pragma omp parallel for schedule(dynamic, 64)
  for (long s = 0; s < nq; ++s) d[s] = nearest_distance(g, &pts[3 * size_t(queries[s])]);
  d.erase(std::remove_if(d.begin(), d.end(), [](float v) { return std::isnan(v); }), d.end());
  if (d.empty()) return 0.f;
  std::sort(d.begin(), d.end());
  // Mean of the central 80%.
  const size_t lo = d.size() / 10, hi = std::max(lo + 1, d.size() - d.size() / 10);
  double sum = 0;
  for (size_t i = lo; i < hi; ++i) sum += d[i];
  return static_cast<float>(sum / static_cast<double>(hi - lo));
}

}  // namespace skirt::render
