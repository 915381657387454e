// local_spacing.cpp: kNN radii on a host uniform grid: points sorted by cell (counting sort), each query
// searching rings of cells outwards until the k-th nearest found is closer than the unsearched rings.
#include "render/local_spacing.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "base/error.hpp"
#include "render/vec3.hpp"

namespace skirt::render {

std::vector<float> local_point_spacing(const float* xyz, size_t n, int k) {
  require(xyz != nullptr || n == 0, ErrorCode::kInvalidArgument, "local_point_spacing: xyz is null");
  require(k >= 1 && k <= 64, ErrorCode::kInvalidArgument, "local_point_spacing: k must be in [1, 64]");
  std::vector<float> out(n, 0.f);
  std::vector<uint32_t> idx;
  for (size_t i = 0; i < n; ++i)
    if (finite3(xyz + 3 * i)) idx.push_back(static_cast<uint32_t>(i));
  if (idx.size() <= static_cast<size_t>(k)) return out;
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) lo[a] = hi[a] = xyz[3 * idx[0] + a];
  for (uint32_t i : idx)
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], xyz[3 * i + a]);
      hi[a] = std::max(hi[a], xyz[3 * i + a]);
    }
  const float longest = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-12f});
  // About k points per occupied cell on a surface sample (m points over ~ per_axis^2 cells).
  const int per_axis = std::clamp(static_cast<int>(std::sqrt(double(idx.size()) / k)), 1, 1024);
  const float h = longest / static_cast<float>(per_axis);
  int dims[3];
  for (int a = 0; a < 3; ++a) dims[a] = std::clamp(static_cast<int>((hi[a] - lo[a]) / h) + 1, 1, 1024);
  auto cell = [&](const float* p, int a) { return std::clamp(static_cast<int>((p[a] - lo[a]) / h), 0, dims[a] - 1); };
  const size_t cells = static_cast<size_t>(dims[0]) * dims[1] * dims[2];
  std::vector<uint32_t> start(cells + 1, 0), sorted(idx.size());
  auto cid = [&](int x, int y, int z) { return (static_cast<size_t>(z) * dims[1] + y) * dims[0] + x; };
  for (uint32_t i : idx) ++start[cid(cell(xyz + 3 * i, 0), cell(xyz + 3 * i, 1), cell(xyz + 3 * i, 2)) + 1];
  for (size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t i : idx) sorted[fill[cid(cell(xyz + 3 * i, 0), cell(xyz + 3 * i, 1), cell(xyz + 3 * i, 2))]++] = i;
  }
  const long m = static_cast<long>(idx.size());
#pragma omp parallel for schedule(dynamic, 256)
  for (long q = 0; q < m; ++q) {
    const uint32_t i = idx[q];
    const float* p = xyz + 3 * i;
    const int c[3] = {cell(p, 0), cell(p, 1), cell(p, 2)};
    std::array<float, 64> best;  // k smallest squared distances, ascending
    int have = 0;
    const int max_ring = std::max({dims[0], dims[1], dims[2]});
    for (int r = 0; r <= max_ring; ++r) {
      // Every point outside rings 0..r is farther than r * h from p.
      if (have == k && best[k - 1] <= (r * h) * (r * h)) break;
      for (int z = c[2] - r; z <= c[2] + r; ++z)
        for (int y = c[1] - r; y <= c[1] + r; ++y)
          for (int x = c[0] - r; x <= c[0] + r; ++x) {
            if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r) continue;
            if (x < 0 || y < 0 || z < 0 || x >= dims[0] || y >= dims[1] || z >= dims[2]) continue;
            const size_t cc = cid(x, y, z);
            for (uint32_t s = start[cc]; s < start[cc + 1]; ++s) {
              const uint32_t j = sorted[s];
              if (j == i) continue;
              const float* o = xyz + 3 * j;
              const float d2 =
                  (o[0] - p[0]) * (o[0] - p[0]) + (o[1] - p[1]) * (o[1] - p[1]) + (o[2] - p[2]) * (o[2] - p[2]);
              if (have < k) {
                best[have++] = d2;
                std::sort(best.begin(), best.begin() + have);
              } else if (d2 < best[k - 1]) {
                int t = k - 1;
                while (t > 0 && best[t - 1] > d2) {
                  best[t] = best[t - 1];
                  --t;
                }
                best[t] = d2;
              }
            }
          }
    }
    double s = 0.0;
    for (int t = 0; t < have; ++t) s += std::sqrt(double(best[t]));
    out[i] = have == k ? static_cast<float>(s / k) : 0.f;
  }
  return out;
}

}  // namespace skirt::render
