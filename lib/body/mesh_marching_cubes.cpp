// mesh_marching_cubes.cpp: the case table is derived, not typed in: for each of the 256 sign patterns the
// crossing segments on the six cube faces are oriented (inside on the right, seen from outside the cube)
// and chained into closed loops, which are triangulated per cell when the vertex positions are known.
#include "body/mesh_marching_cubes.hpp"

#include <algorithm>
#include <array>
#include <string>

#include "base/error.hpp"

namespace skirt::body {
namespace {

struct CaseTable {
  int edge_corner[12][2];                    // corners (bit0 = x, bit1 = y, bit2 = z) joined by each cube edge
  int edge_axis[12];                         // 0, 1, 2
  int edge_faces[12];                        // bit mask of the two cube faces (0..5) holding each edge
  std::vector<std::vector<int>> loops[256];  // closed loops of cube edge indices per sign pattern
};

CaseTable build_table() {
  CaseTable t;
  int edge_of[8][8];
  int ne = 0;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 8; ++c)
      if (!(c & (1 << a))) {
        t.edge_corner[ne][0] = c;
        t.edge_corner[ne][1] = c | (1 << a);
        t.edge_axis[ne] = a;
        edge_of[c][c | (1 << a)] = edge_of[c | (1 << a)][c] = ne;
        ++ne;
      }
  // The six faces, corners listed counter-clockwise seen from outside the cube.
  int faces[6][4];
  for (int a = 0, fi = 0; a < 3; ++a)
    for (int s = 0; s < 2; ++s, ++fi) {
      const int b = (a + 1) % 3, c = (a + 2) % 3;
      const int ub[4] = {0, 1, 1, 0}, uc[4] = {0, 0, 1, 1};
      for (int k = 0; k < 4; ++k) {
        // For the negative face the (b, c) square is walked the other way round.
        const int kk = s ? k : (4 - k) % 4;
        faces[fi][k] = (s << a) | (ub[kk] << b) | (uc[kk] << c);
      }
    }
  for (int e = 0; e < 12; ++e) {
    t.edge_faces[e] = 0;
    for (int fi = 0; fi < 6; ++fi)
      for (int k = 0; k < 4; ++k)
        if ((faces[fi][k] == t.edge_corner[e][0] && faces[fi][(k + 1) % 4] == t.edge_corner[e][1]) ||
            (faces[fi][k] == t.edge_corner[e][1] && faces[fi][(k + 1) % 4] == t.edge_corner[e][0]))
          t.edge_faces[e] |= 1 << fi;
  }
  bool reverse = false;
  for (int config = 0; config < 256; ++config) {
    int next[12];
    for (int& n : next) n = -1;
    for (const auto& q : faces) {
      bool in[4];
      int count = 0;
      for (int k = 0; k < 4; ++k) count += in[k] = (config >> q[k]) & 1;
      if (count == 0 || count == 4) continue;
      // Each maximal run of inside corners (walking counter-clockwise) gives one segment entry -> exit;
      // alternating faces thus keep their two inside corners apart.
      for (int k = 0; k < 4; ++k) {
        if (!in[k] || in[(k + 3) % 4]) continue;
        int m = k;
        while (in[(m + 1) % 4]) m = (m + 1) % 4;
        next[edge_of[q[(k + 3) % 4]][q[k]]] = edge_of[q[m]][q[(m + 1) % 4]];
      }
    }
    bool seen[12] = {};
    for (int e = 0; e < 12; ++e) {
      if (next[e] < 0 || seen[e]) continue;
      std::vector<int> loop;
      for (int x = e; !seen[x]; x = next[x]) {
        seen[x] = true;
        loop.push_back(x);
      }
      t.loops[config].push_back(loop);
    }
    if (config == 1) {
      // Only corner 0 inside: the triangle must face away from it, towards (1, 1, 1).
      const auto& l = t.loops[1][0];
      float p[3][3];
      for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 3; ++k) p[i][k] = k == t.edge_axis[l[i]] ? 0.5f : 0.f;
      const float e1[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
      const float e2[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
      const float dot =
          (e1[1] * e2[2] - e1[2] * e2[1]) + (e1[2] * e2[0] - e1[0] * e2[2]) + (e1[0] * e2[1] - e1[1] * e2[0]);
      reverse = dot < 0;
    }
  }
  if (reverse)
    for (auto& ls : t.loops)
      for (auto& l : ls) std::reverse(l.begin(), l.end());
  return t;
}

const CaseTable& table() {
  static const CaseTable t = build_table();
  return t;
}

float dist2(const float* a, const float* b) {
  const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

}  // namespace

TriMesh marching_cubes(const ScalarGrid& g) {
  require(g.nx >= 2 && g.ny >= 2 && g.nz >= 2, ErrorCode::kInvalidArgument,
          "marching_cubes: grid must be at least 2x2x2");
  const size_t np = size_t(g.nx) * g.ny * g.nz;
  require(g.values.size() == np, ErrorCode::kInvalidSize,
          "marching_cubes: values has " + std::to_string(g.values.size()) + " entries, expected " + std::to_string(np));
  const CaseTable& t = table();
  TriMesh m;
  std::vector<int> vid(3 * np, -1);
  const int sx = 1, sy = g.nx, sz = g.nx * g.ny;
  auto vertex = [&](size_t cell, int e) {
    const int c0 = t.edge_corner[e][0], c1 = t.edge_corner[e][1];
    const size_t p0 = cell + (c0 & 1) * sx + ((c0 >> 1) & 1) * sy + ((c0 >> 2) & 1) * size_t(sz);
    const size_t p1 = cell + (c1 & 1) * sx + ((c1 >> 1) & 1) * sy + ((c1 >> 2) & 1) * size_t(sz);
    int& id = vid[3 * p0 + t.edge_axis[e]];
    if (id >= 0) return id;
    const float f0 = g.values[p0], f1 = g.values[p1];
    float a = f0 / (f0 - f1);
    a = a < 0.02f ? 0.02f : (a > 0.98f ? 0.98f : a);
    const int i = int(p0 % g.nx), j = int((p0 / g.nx) % g.ny), k = int(p0 / sz);
    float pos[3] = {g.origin[0] + g.h * i, g.origin[1] + g.h * j, g.origin[2] + g.h * k};
    pos[t.edge_axis[e]] += a * g.h;
    id = m.num_vertices();
    m.v.insert(m.v.end(), pos, pos + 3);
    return id;
  };
  for (int k = 0; k + 1 < g.nz; ++k)
    for (int j = 0; j + 1 < g.ny; ++j)
      for (int i = 0; i + 1 < g.nx; ++i) {
        const size_t cell = i + size_t(g.nx) * (j + size_t(g.ny) * k);
        int config = 0;
        for (int c = 0; c < 8; ++c) {
          const size_t p = cell + (c & 1) * sx + ((c >> 1) & 1) * sy + ((c >> 2) & 1) * size_t(sz);
          if (g.values[p] < 0) config |= 1 << c;
        }
        for (const auto& loop : t.loops[config]) {
          int ids[12];
          const int n = static_cast<int>(loop.size());
          for (int q = 0; q < n; ++q) ids[q] = vertex(cell, loop[q]);
          // Fan from an apex none of whose diagonals joins two edges of one cube face: such a diagonal
          // lies in this cube only, so it cannot meet another cube's triangles. Among valid apexes take
          // the one with the shortest diagonals; if there is none, fan from a new vertex at the centroid.
          int apex = -1;
          float best = 0;
          for (int s = 0; s < n; ++s) {
            bool ok = true;
            float len = 0;
            for (int q = 2; q + 1 < n && ok; ++q) {
              ok = !(t.edge_faces[loop[s]] & t.edge_faces[loop[(s + q) % n]]);
              len += dist2(&m.v[3 * ids[s]], &m.v[3 * ids[(s + q) % n]]);
            }
            if (ok && (apex < 0 || len < best)) apex = s, best = len;
          }
          if (apex >= 0) {
            for (int q = 1; q + 1 < n; ++q) {
              m.f.push_back(ids[apex]);
              m.f.push_back(ids[(apex + q) % n]);
              m.f.push_back(ids[(apex + q + 1) % n]);
            }
          } else {
            float c[3] = {0, 0, 0};
            for (int q = 0; q < n; ++q)
              for (int k = 0; k < 3; ++k) c[k] += m.v[3 * ids[q] + k] / n;
            const int centre = m.num_vertices();
            m.v.insert(m.v.end(), c, c + 3);
            for (int q = 0; q < n; ++q) {
              m.f.push_back(centre);
              m.f.push_back(ids[q]);
              m.f.push_back(ids[(q + 1) % n]);
            }
          }
        }
      }
  return m;
}

}  // namespace skirt::body
