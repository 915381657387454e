// inside_mask.cpp: scanline winding numbers. A face is hit by the x line through (y, z) when (y, z) is
// inside its yz projection; edge functions are evaluated in a canonical vertex order with a fixed
// tie-break, so a line through a shared edge is counted by exactly one of the two faces.
#include "field/inside_mask.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace skirt::field {
namespace {

// Edge function of p against the edge from vertex u to vertex v (indices iu < iv), canonical form;
// zero values get a sign from the edge direction so that both faces of an edge agree.
inline int edge_side(const float* u, const float* v, float py, float pz) {
  const double e = double(v[1] - u[1]) * (pz - u[2]) - double(v[2] - u[2]) * (py - u[1]);
  if (e > 0) return 1;
  if (e < 0) return -1;
  const float dy = v[1] - u[1], dz = v[2] - u[2];
  return (dy > 0 || (dy == 0 && dz > 0)) ? 1 : -1;
}

}  // namespace

std::vector<uint8_t> inside_mask(const std::vector<float>& vertices, const std::vector<int>& faces, const GridSpec& g) {
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  std::vector<std::vector<std::pair<float, int>>> rows(static_cast<size_t>(ny) * nz);  // (x, +-1)
  const float hy = g.spacing(1), hz = g.spacing(2);
  const size_t nf = faces.size() / 3;
  for (size_t f = 0; f < nf; ++f) {
    const int id[3] = {faces[f * 3], faces[f * 3 + 1], faces[f * 3 + 2]};
    const float* P[3] = {&vertices[id[0] * 3], &vertices[id[1] * 3], &vertices[id[2] * 3]};
    // Orientation of the yz projection: the x component of the face normal.
    const double nxf =
        double(P[1][1] - P[0][1]) * (P[2][2] - P[0][2]) - double(P[1][2] - P[0][2]) * (P[2][1] - P[0][1]);
    if (nxf == 0) continue;  // parallel to the lines: never crossed (its neighbours carry the crossing)
    const int sigma = nxf > 0 ? 1 : -1;
    float ylo = std::min({P[0][1], P[1][1], P[2][1]}), yhi = std::max({P[0][1], P[1][1], P[2][1]});
    float zlo = std::min({P[0][2], P[1][2], P[2][2]}), zhi = std::max({P[0][2], P[1][2], P[2][2]});
    const int y0 = std::max(0, static_cast<int>(std::ceil((ylo - g.lo[1]) / hy)));
    const int y1 = std::min(ny - 1, static_cast<int>(std::floor((yhi - g.lo[1]) / hy)));
    const int z0 = std::max(0, static_cast<int>(std::ceil((zlo - g.lo[2]) / hz)));
    const int z1 = std::min(nz - 1, static_cast<int>(std::floor((zhi - g.lo[2]) / hz)));
    for (int z = z0; z <= z1; ++z) {
      const float pz = g.coord(2, z);
      for (int y = y0; y <= y1; ++y) {
        const float py = g.coord(1, y);
        bool in = true;
        for (int e = 0; e < 3 && in; ++e) {
          const int a = e, b = (e + 1) % 3;
          // Interior side of edge a->b is sigma; evaluate in canonical (lower index first) order.
          const int s = id[a] < id[b] ? edge_side(P[a], P[b], py, pz) : -edge_side(P[b], P[a], py, pz);
          in = s == sigma;
        }
        if (!in) continue;
        // x of the crossing: solve the plane equation n.(p - P0) = 0 for x.
        const double ex[3] = {P[1][0] - P[0][0], P[1][1] - P[0][1], P[1][2] - P[0][2]};
        const double fx[3] = {P[2][0] - P[0][0], P[2][1] - P[0][1], P[2][2] - P[0][2]};
        const double n[3] = {ex[1] * fx[2] - ex[2] * fx[1], ex[2] * fx[0] - ex[0] * fx[2],
                             ex[0] * fx[1] - ex[1] * fx[0]};
        const double xc = P[0][0] - (n[1] * (py - P[0][1]) + n[2] * (pz - P[0][2])) / n[0];
        // Entering the solid along +x crosses a face whose outward normal points to -x.
        rows[static_cast<size_t>(z) * ny + y].emplace_back(static_cast<float>(xc), n[0] < 0 ? 1 : -1);
      }
    }
  }
  std::vector<uint8_t> mask(g.voxels(), 0);
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      auto& r = rows[static_cast<size_t>(z) * ny + y];
      if (r.empty()) continue;
      std::sort(r.begin(), r.end());
      size_t c = 0;
      int wind = 0;
      for (int x = 0; x < nx; ++x) {
        const float px = g.coord(0, x);
        while (c < r.size() && r[c].first < px) wind += r[c++].second;
        mask[g.index(x, y, z)] = wind > 0 ? 1 : 0;
      }
    }
  return mask;
}

}  // namespace skirt::field
