// mesh_topology.cpp: the checks work on sorted half-edge lists, so they are exact and deterministic.
#include "body/mesh_topology.hpp"

#include <algorithm>
#include <tuple>

#include "body/mesh_ops.hpp"

namespace skirt::body {

MeshTopology analyse_topology(const std::vector<int>& f, int num_vertices) {
  MeshTopology r;
  r.num_faces = static_cast<int>(f.size() / 3);
  std::vector<char> used(num_vertices, 0);
  // Half-edges (lo, hi, +1 if stored lo->hi else -1).
  std::vector<std::tuple<int, int, int>> he;
  for (size_t t = 0; t < f.size(); t += 3) {
    const int a = f[t], b = f[t + 1], c = f[t + 2];
    if (a == b || b == c || a == c) ++r.degenerate_faces;
    for (int k = 0; k < 3; ++k) {
      const int u = f[t + k], w = f[t + (k + 1) % 3];
      used[u] = 1;
      he.emplace_back(std::min(u, w), std::max(u, w), u < w ? 1 : -1);
    }
  }
  r.num_vertices = static_cast<int>(std::count(used.begin(), used.end(), 1));
  std::sort(he.begin(), he.end());
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    int dir = 0;
    while (j < he.size() && std::get<0>(he[j]) == std::get<0>(he[i]) && std::get<1>(he[j]) == std::get<1>(he[i]))
      dir += std::get<2>(he[j++]);
    const size_t n = j - i;
    ++r.num_edges;
    if (n == 1) ++r.boundary_edges;
    if (n > 2) ++r.nonmanifold_edges;
    if (n == 2 && dir != 0) ++r.misoriented_edges;
    i = j;
  }
  // Fans: around each vertex, join incident faces that share an edge through it.
  std::vector<std::vector<int>> vf(num_vertices);
  for (int t = 0; t < r.num_faces; ++t)
    for (int k = 0; k < 3; ++k) vf[f[3 * t + k]].push_back(t);
  for (int v = 0; v < num_vertices; ++v) {
    const auto& fs = vf[v];
    if (fs.empty()) continue;
    std::vector<int> parent(fs.size());
    for (size_t i = 0; i < fs.size(); ++i) parent[i] = int(i);
    auto root = [&](int x) {
      while (parent[x] != x) x = parent[x];
      return x;
    };
    for (size_t i = 0; i < fs.size(); ++i)
      for (size_t j = i + 1; j < fs.size(); ++j) {
        int shared = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            if (f[3 * fs[i] + a] == f[3 * fs[j] + b] && f[3 * fs[i] + a] != v) ++shared;
        if (shared) parent[root(int(i))] = root(int(j));
      }
    int fans = 0;
    for (size_t i = 0; i < fs.size(); ++i) fans += root(int(i)) == int(i);
    if (fans > 1) ++r.nonmanifold_vertices;
  }
  face_components(f, num_vertices, &r.components);
  r.euler = r.num_vertices - r.num_edges + r.num_faces;
  return r;
}

}  // namespace skirt::body
