// metrics.cpp: penetration, stretch and slice measures (see metrics.hpp).
#include "synth/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "base/error.hpp"
#include "synth/collider.hpp"
#include "synth/scan.hpp"

namespace skirt::synth {

namespace {

float tri_area(const float* a, const float* b, const float* c) {
  const float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  const float x = u[1] * v[2] - u[2] * v[1], y = u[2] * v[0] - u[0] * v[2], z = u[0] * v[1] - u[1] * v[0];
  return 0.5f * std::sqrt(x * x + y * y + z * z);
}

}  // namespace

PenetrationStats penetration(const std::vector<float>& body_vertices, const std::vector<int>& body_faces,
                             const std::vector<float>& points, float tolerance) {
  PenetrationStats s;
  s.vertices = static_cast<int>(points.size() / 3);
  if (s.vertices == 0) return s;
  MeshCollider near(0.1f);
  near.set_frame(body_vertices, body_vertices, body_faces);
  VerticalParity inside(body_vertices, body_faces, 0.01f);
  std::vector<float> dist(s.vertices);
#pragma omp parallel for schedule(static)
  for (int i = 0; i < s.vertices; ++i) {
    const float* p = &points[i * 3];
    const ColliderHit h = near.query(p, 1.f);
    const float d = h.found ? std::abs(h.dist) : 0.1f;
    dist[i] = inside.inside(p) ? -d : d;
  }
  s.min_signed_distance = *std::min_element(dist.begin(), dist.end());
  for (float d : dist) s.inside_beyond_tolerance += d < -tolerance;
  s.fraction_ok = 1.f - static_cast<float>(s.inside_beyond_tolerance) / s.vertices;
  for (float& d : dist) d = std::abs(d);
  std::nth_element(dist.begin(), dist.begin() + dist.size() / 2, dist.end());
  s.median_distance = dist[dist.size() / 2];
  return s;
}

StretchStats stretch(const Garment& g, const std::vector<float>& v) {
  require(static_cast<int>(v.size()) == g.num_vertices() * 3, ErrorCode::kInvalidSize,
          "stretch: vertex count does not match the garment");
  StretchStats s;
  std::vector<float> ratios;
  for (size_t f = 0; f < g.faces.size(); f += 3) {
    const int a = g.faces[f], b = g.faces[f + 1], c = g.faces[f + 2];
    const float r0 = tri_area(&g.rest[a * 3], &g.rest[b * 3], &g.rest[c * 3]);
    const float r1 = tri_area(&v[a * 3], &v[b * 3], &v[c * 3]);
    if (r0 > 1e-10f) ratios.push_back(r1 / r0);
    for (int e = 0; e < 3; ++e) {
      const int p = g.faces[f + e], q = g.faces[f + (e + 1) % 3];
      float l0 = 0, l1 = 0;
      for (int k = 0; k < 3; ++k) {
        l0 += (g.rest[p * 3 + k] - g.rest[q * 3 + k]) * (g.rest[p * 3 + k] - g.rest[q * 3 + k]);
        l1 += (v[p * 3 + k] - v[q * 3 + k]) * (v[p * 3 + k] - v[q * 3 + k]);
      }
      if (l0 > 1e-12f) s.max_edge_ratio = std::max(s.max_edge_ratio, std::sqrt(l1 / l0));
    }
  }
  if (!ratios.empty()) {
    s.max_area_ratio = *std::max_element(ratios.begin(), ratios.end());
    std::sort(ratios.begin(), ratios.end());
    s.p99_area_ratio = ratios[std::min(ratios.size() - 1, static_cast<size_t>(0.99 * ratios.size()))];
  }
  return s;
}

SliceResult slice(const std::vector<float>& v, const std::vector<int>& faces, float h) {
  // Each crossing edge (a, b) carries one point; each crossed triangle links its two crossing edges.
  using Edge = std::pair<int, int>;
  std::map<Edge, std::vector<int>> edge_tris;  // crossing edge -> triangles using it
  std::vector<std::pair<Edge, Edge>> links;    // per crossed triangle
  auto above = [&](int i) { return v[i * 3 + 1] >= h; };
  for (size_t f = 0; f < faces.size(); f += 3) {
    std::vector<Edge> cross;
    for (int e = 0; e < 3; ++e) {
      const int a = faces[f + e], b = faces[f + (e + 1) % 3];
      if (above(a) != above(b)) cross.push_back({std::min(a, b), std::max(a, b)});
    }
    if (cross.size() != 2) continue;
    const int t = static_cast<int>(links.size());
    links.push_back({cross[0], cross[1]});
    edge_tris[cross[0]].push_back(t);
    edge_tris[cross[1]].push_back(t);
  }
  auto point = [&](const Edge& e, std::vector<float>& out) {
    const float* a = &v[e.first * 3];
    const float* b = &v[e.second * 3];
    const float s = (h - a[1]) / (b[1] - a[1]);
    out.push_back(a[0] + s * (b[0] - a[0]));
    out.push_back(a[2] + s * (b[2] - a[2]));
  };
  SliceResult r;
  std::vector<char> used(links.size(), 0);
  // Walk from each unused triangle in both directions; a walk that returns to its start is a loop.
  for (size_t start = 0; start < links.size(); ++start) {
    if (used[start]) continue;
    std::vector<float> loop;
    used[start] = 1;
    Edge first = links[start].first, e = links[start].second;
    point(first, loop);
    int t = static_cast<int>(start);
    bool closed = false, open = false;
    while (true) {
      point(e, loop);
      const auto& ts = edge_tris[e];
      int next = -1;
      for (int u : ts)
        if (u != t) next = u;
      if (next < 0) {
        open = true;
        break;
      }
      if (next == static_cast<int>(start)) {
        closed = true;
        break;
      }
      if (used[next]) {
        open = true;  // non-manifold crossing: count as open
        break;
      }
      used[next] = 1;
      t = next;
      e = links[next].first == e ? links[next].second : links[next].first;
    }
    if (closed) {
      loop.resize(loop.size() - 2);  // the last point repeats the first crossing edge
      r.loops.push_back(std::move(loop));
    } else if (open) {
      ++r.open_chains;
      // Walk the other way from the start so the chain's triangles are used once.
      Edge back = first;
      int tt = static_cast<int>(start);
      while (true) {
        int next = -1;
        for (int u : edge_tris[back])
          if (u != tt) next = u;
        if (next < 0 || used[next]) break;
        used[next] = 1;
        tt = next;
        back = links[next].first == back ? links[next].second : links[next].first;
      }
    }
  }
  return r;
}

bool loop_contains(const std::vector<float>& q, float x, float z) {
  bool in = false;
  const size_t n = q.size() / 2;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const float xi = q[i * 2], zi = q[i * 2 + 1], xj = q[j * 2], zj = q[j * 2 + 1];
    if ((zi > z) != (zj > z) && x < (xj - xi) * (z - zi) / (zj - zi) + xi) in = !in;
  }
  return in;
}

}  // namespace skirt::synth
