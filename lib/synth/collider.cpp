// collider.cpp: MeshCollider (swept-box uniform grid over a linearly moving triangle mesh) and the
// closest point on a triangle.
#include "synth/collider.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "base/error.hpp"
#include "body/mesh_normals.hpp"

namespace skirt::synth {

namespace {

inline float dot3(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

float closest_point_on_triangle(const float* p, const float* a, const float* b, const float* c, float bary[3]) {
  float ab[3], ac[3], ap[3];
  for (int k = 0; k < 3; ++k) ab[k] = b[k] - a[k], ac[k] = c[k] - a[k], ap[k] = p[k] - a[k];
  auto finish = [&](float u, float v, float w) {
    bary[0] = u, bary[1] = v, bary[2] = w;
    float d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const float q = u * a[k] + v * b[k] + w * c[k] - p[k];
      d2 += q * q;
    }
    return d2;
  };
  const float d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0 && d2 <= 0) return finish(1, 0, 0);
  float bp[3];
  for (int k = 0; k < 3; ++k) bp[k] = p[k] - b[k];
  const float d3 = dot3(ab, bp), d4 = dot3(ac, bp);
  if (d3 >= 0 && d4 <= d3) return finish(0, 1, 0);
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const float v = d1 / (d1 - d3);
    return finish(1 - v, v, 0);
  }
  float cp[3];
  for (int k = 0; k < 3; ++k) cp[k] = p[k] - c[k];
  const float d5 = dot3(ab, cp), d6 = dot3(ac, cp);
  if (d6 >= 0 && d5 <= d6) return finish(0, 0, 1);
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const float w = d2 / (d2 - d6);
    return finish(1 - w, 0, w);
  }
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const float w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return finish(0, 1 - w, w);
  }
  const float denom = va + vb + vc;
  if (!(std::abs(denom) > 1e-30f)) return finish(1, 0, 0);  // degenerate triangle
  const float v = vb / denom, w = vc / denom;
  return finish(1 - v - w, v, w);
}

void MeshCollider::set_frame(const std::vector<float>& start, const std::vector<float>& end,
                             const std::vector<int>& faces, const float* roi) {
  require(start.size() == end.size() && start.size() % 3 == 0, ErrorCode::kInvalidSize,
          "MeshCollider: start and end vertex arrays differ in size");
  v0_ = start;
  v1_ = end;
  if (faces != faces_ || rim_.empty()) {
    faces_ = faces;
    std::map<std::pair<int, int>, int> uses;
    for (size_t f = 0; f < faces.size(); f += 3)
      for (int e = 0; e < 3; ++e) {
        const int a = faces[f + e], b = faces[f + (e + 1) % 3];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    std::vector<char> on_rim(start.size() / 3, 0);
    rim_.assign(faces.size() / 3, 0);
    for (size_t f = 0; f < faces.size(); f += 3)
      for (int e = 0; e < 3; ++e) {
        const int a = faces[f + e], b = faces[f + (e + 1) % 3];
        if (uses[{std::min(a, b), std::max(a, b)}] == 1) rim_[f / 3] |= 1 << e, on_rim[a] = on_rim[b] = 1;
      }
    for (size_t f = 0; f < faces.size(); f += 3)
      for (int k = 0; k < 3; ++k)
        if (on_rim[faces[f + k]]) rim_[f / 3] |= 1 << (3 + k);
  }
  body::compute_vertex_normals(v0_, faces_, n0_);
  body::compute_vertex_normals(v1_, faces_, n1_);
  const int F = num_faces();
  boxes_.assign(static_cast<size_t>(F) * 6, 0.f);
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  std::vector<char> active(F, 1);
  max_motion_ = 0.f;
  for (int f = 0; f < F; ++f) {
    float* bx = &boxes_[f * 6];
    for (int k = 0; k < 3; ++k) bx[k] = 1e30f, bx[3 + k] = -1e30f;
    for (int c = 0; c < 3; ++c) {
      const int v = faces_[f * 3 + c];
      for (int k = 0; k < 3; ++k) {
        bx[k] = std::min({bx[k], v0_[v * 3 + k], v1_[v * 3 + k]});
        bx[3 + k] = std::max({bx[3 + k], v0_[v * 3 + k], v1_[v * 3 + k]});
      }
    }
    if (roi)
      for (int k = 0; k < 3; ++k)
        if (bx[k] > roi[3 + k] || bx[3 + k] < roi[k]) active[f] = 0;
    if (!active[f]) continue;
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], bx[k] - radius_), hi[k] = std::max(hi[k], bx[3 + k] + radius_);
    for (int c = 0; c < 3; ++c) {
      const int v = faces_[f * 3 + c];
      float d2 = 0.f;
      for (int k = 0; k < 3; ++k) d2 += (v1_[v * 3 + k] - v0_[v * 3 + k]) * (v1_[v * 3 + k] - v0_[v * 3 + k]);
      max_motion_ = std::max(max_motion_, std::sqrt(d2));
    }
  }
  if (lo[0] > hi[0]) lo[0] = lo[1] = lo[2] = hi[0] = hi[1] = hi[2] = 0.f;
  cell_ = std::max(radius_, 0.015f);
  for (int k = 0; k < 3; ++k) {
    origin_[k] = lo[k];
    dims_[k] = std::max(1, static_cast<int>(std::ceil((hi[k] - lo[k]) / cell_)));
  }
  const size_t cells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
  require(cells < (1u << 26), ErrorCode::kInvalidArgument, "MeshCollider: mesh too large for the contact grid");
  cell_start_.assign(cells + 1, 0);
  auto range = [&](const float* bx, int r[6]) {
    for (int k = 0; k < 3; ++k) {
      r[k] = std::clamp(static_cast<int>((bx[k] - radius_ - origin_[k]) / cell_), 0, dims_[k] - 1);
      r[3 + k] = std::clamp(static_cast<int>((bx[3 + k] + radius_ - origin_[k]) / cell_), 0, dims_[k] - 1);
    }
  };
  // Two passes (count, fill) keep the cell lists in face order: deterministic.
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
      cell_faces_.assign(cell_start_[cells], 0);
      fill.assign(cell_start_.begin(), cell_start_.end() - 1);
    }
    for (int f = 0; f < F; ++f) {
      if (!active[f]) continue;
      int r[6];
      range(&boxes_[f * 6], r);
      for (int z = r[2]; z <= r[5]; ++z)
        for (int y = r[1]; y <= r[4]; ++y)
          for (int x = r[0]; x <= r[3]; ++x) {
            const size_t c = (static_cast<size_t>(z) * dims_[1] + y) * dims_[0] + x;
            if (pass == 0)
              ++cell_start_[c + 1];
            else
              cell_faces_[fill[c]++] = f;
          }
    }
  }
}

ColliderHit MeshCollider::query(const float* p, float t, int hint) const {
  ColliderHit hit;
  int ci[3];
  for (int k = 0; k < 3; ++k) {
    const float u = (p[k] - origin_[k]) / cell_;
    if (!(u >= 0.f) || u >= dims_[k]) return hit;
    ci[k] = static_cast<int>(u);
  }
  const size_t c = (static_cast<size_t>(ci[2]) * dims_[1] + ci[1]) * dims_[0] + ci[0];
  float best = radius_ * radius_;
  const float s = 1.f - t;
  // Exact closest point on face f at time t, if it beats the best so far.
  auto test = [&](int f) {
    float tri[9];
    for (int k = 0; k < 3; ++k) {
      const int v = faces_[f * 3 + k];
      for (int d = 0; d < 3; ++d) tri[k * 3 + d] = s * v0_[v * 3 + d] + t * v1_[v * 3 + d];
    }
    float bary[3];
    const float d2 = closest_point_on_triangle(p, tri, tri + 3, tri + 6, bary);
    if (d2 < best) {
      best = d2;
      hit.found = true;
      hit.face = f;
      for (int k = 0; k < 3; ++k) hit.bary[k] = bary[k];
      for (int d = 0; d < 3; ++d) hit.point[d] = bary[0] * tri[d] + bary[1] * tri[3 + d] + bary[2] * tri[6 + d];
    }
  };
  if (hint >= 0 && hint < num_faces()) test(hint);
  for (uint32_t i = cell_start_[c]; i < cell_start_[c + 1]; ++i) {
    const int f = cell_faces_[i];
    if (f == hint) continue;
    // Squared distance from p to the face's swept box: a lower bound on its distance at any time.
    const float* bx = &boxes_[f * 6];
    float b2 = 0.f;
    for (int k = 0; k < 3; ++k) {
      const float e = std::max({bx[k] - p[k], 0.f, p[k] - bx[3 + k]});
      b2 += e * e;
    }
    if (b2 >= best) continue;
    test(f);
  }
  if (!hit.found) return hit;
  float n[3] = {0, 0, 0};
  for (int k = 0; k < 3; ++k) {
    const int v = faces_[hit.face * 3 + k];
    for (int d = 0; d < 3; ++d) n[d] += hit.bary[k] * (s * n0_[v * 3 + d] + t * n1_[v * 3 + d]);
  }
  const float nl = std::sqrt(dot3(n, n));
  if (nl > 1e-12f)
    for (int d = 0; d < 3; ++d) hit.normal[d] = n[d] / nl;
  float dp[3] = {p[0] - hit.point[0], p[1] - hit.point[1], p[2] - hit.point[2]};
  const float dist = std::sqrt(best);
  const unsigned char rim = rim_[hit.face];
  if (rim) {
    // Foot point on a rim feature: a corner (two zero barycentrics) or an edge (one zero).
    bool on_rim = false;
    for (int k = 0; k < 3; ++k) {
      const bool zk = hit.bary[k] <= 0.f, z1 = hit.bary[(k + 1) % 3] <= 0.f, z2 = hit.bary[(k + 2) % 3] <= 0.f;
      if (!zk && z1 && z2 && (rim & (1 << (3 + k)))) on_rim = true;         // corner k
      if (zk && !z1 && !z2 && (rim & (1 << ((k + 1) % 3)))) on_rim = true;  // edge opposite corner k
    }
    if (on_rim && dist > 1e-6f && std::abs(dot3(dp, hit.normal)) < 0.7f * dist) {
      ColliderHit none;
      return none;
    }
  }
  hit.dist = dot3(dp, hit.normal) < 0.f ? -dist : dist;
  return hit;
}

void MeshCollider::point_at(const ColliderHit& hit, float t, float out[3]) const {
  const float s = 1.f - t;
  for (int d = 0; d < 3; ++d) out[d] = 0.f;
  for (int k = 0; k < 3; ++k) {
    const int v = faces_[hit.face * 3 + k];
    for (int d = 0; d < 3; ++d) out[d] += hit.bary[k] * (s * v0_[v * 3 + d] + t * v1_[v * 3 + d]);
  }
}

}  // namespace skirt::synth
