// mesh_ops.cpp: implementation of the mesh utilities (deterministic: no hashing, no threads).
#include "body/mesh_ops.hpp"

#include <algorithm>
#include <numeric>
#include <tuple>

namespace skirt::body {
namespace {

// Undirected edges as (lo, hi, face), sorted, so faces sharing an edge are adjacent in the list.
std::vector<std::tuple<int, int, int>> sorted_edges(const std::vector<int>& f) {
  std::vector<std::tuple<int, int, int>> e;
  e.reserve(f.size());
  for (size_t t = 0; t < f.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const int a = f[t + k], b = f[t + (k + 1) % 3];
      e.emplace_back(std::min(a, b), std::max(a, b), int(t / 3));
    }
  std::sort(e.begin(), e.end());
  return e;
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace

std::vector<std::vector<int>> vertex_neighbors(const std::vector<int>& f, int num_vertices) {
  std::vector<std::vector<int>> n(num_vertices);
  for (size_t t = 0; t < f.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      n[f[t + k]].push_back(f[t + (k + 1) % 3]);
      n[f[t + k]].push_back(f[t + (k + 2) % 3]);
    }
  for (auto& l : n) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  return n;
}

std::vector<int> face_components(const std::vector<int>& f, int num_vertices, int* num_components) {
  const int nf = static_cast<int>(f.size() / 3);
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  const auto e = sorted_edges(f);
  for (size_t i = 1; i < e.size(); ++i)
    if (std::get<0>(e[i]) == std::get<0>(e[i - 1]) && std::get<1>(e[i]) == std::get<1>(e[i - 1])) {
      const int a = find_root(parent, std::get<2>(e[i])), b = find_root(parent, std::get<2>(e[i - 1]));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  std::vector<int> comp(nf), label(nf, -1);
  int count = 0;
  for (int t = 0; t < nf; ++t) {
    const int r = find_root(parent, t);
    if (label[r] < 0) label[r] = count++;
    comp[t] = label[r];
  }
  if (num_components) *num_components = count;
  return comp;
}

TriMesh keep_largest_component(const TriMesh& m) {
  int nc = 0;
  const auto comp = face_components(m.f, m.num_vertices(), &nc);
  std::vector<int> size(nc, 0);
  for (int c : comp) ++size[c];
  const int best = int(std::max_element(size.begin(), size.end()) - size.begin());
  std::vector<int> remap(m.num_vertices(), -1);
  for (int t = 0; t < m.num_faces(); ++t)
    if (comp[t] == best)
      for (int k = 0; k < 3; ++k) remap[m.f[3 * t + k]] = 0;
  TriMesh out;
  for (int i = 0; i < m.num_vertices(); ++i)
    if (remap[i] == 0) {
      remap[i] = out.num_vertices();
      out.v.insert(out.v.end(), m.v.begin() + 3 * i, m.v.begin() + 3 * i + 3);
    }
  for (int t = 0; t < m.num_faces(); ++t)
    if (comp[t] == best)
      for (int k = 0; k < 3; ++k) out.f.push_back(remap[m.f[3 * t + k]]);
  return out;
}

void taubin_smooth(std::vector<float>& v, const std::vector<std::vector<int>>& nbrs, int iterations, float lambda,
                   float mu) {
  std::vector<float> lap(v.size());
  auto step = [&](float factor) {
    for (size_t i = 0; i < nbrs.size(); ++i) {
      double c[3] = {0, 0, 0};
      for (int j : nbrs[i])
        for (int k = 0; k < 3; ++k) c[k] += v[3 * j + k];
      const double inv = nbrs[i].empty() ? 0.0 : 1.0 / nbrs[i].size();
      for (int k = 0; k < 3; ++k) lap[3 * i + k] = nbrs[i].empty() ? 0.f : float(c[k] * inv - v[3 * i + k]);
    }
    for (size_t i = 0; i < v.size(); ++i) v[i] += factor * lap[i];
  };
  for (int it = 0; it < iterations; ++it) {
    step(lambda);
    step(mu);
  }
}

}  // namespace skirt::body
