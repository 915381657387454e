// closest_point.cpp: Voronoi-region closest point on a triangle; degenerate triangles fall back to
// the nearest of their three edges so the result is always finite.
#include "field/closest_point.hpp"

#include <cmath>

namespace skirt::field {
namespace {

inline float dot3(const float* u, const float* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; }
inline void sub3(const float* u, const float* v, float* o) {
  o[0] = u[0] - v[0];
  o[1] = u[1] - v[1];
  o[2] = u[2] - v[2];
}

// Squared distance from p to the foot point s*a + t*b + u*c.
inline float dist2_at(const float* p, const float* a, const float* b, const float* c, float s, float t, float u) {
  float d2 = 0.f;
  for (int k = 0; k < 3; ++k) {
    const float q = s * a[k] + t * b[k] + u * c[k] - p[k];
    d2 += q * q;
  }
  return d2;
}

// Closest point on segment ab: parameter t in [0,1] of a + t(b-a).
inline float segment_param(const float* p, const float* a, const float* b) {
  float ab[3], ap[3];
  sub3(b, a, ab);
  sub3(p, a, ap);
  const float len2 = dot3(ab, ab);
  if (!(len2 > 0.f)) return 0.f;
  const float t = dot3(ap, ab) / len2;
  return t < 0.f ? 0.f : (t > 1.f ? 1.f : t);
}

TriangleHit degenerate(const float* p, const float* a, const float* b, const float* c) {
  TriangleHit best;
  best.dist2 = INFINITY;
  const float* v[3] = {a, b, c};
  for (int e = 0; e < 3; ++e) {
    const int i = e, j = (e + 1) % 3;
    const float t = segment_param(p, v[i], v[j]);
    float bary[3] = {0, 0, 0};
    bary[i] = 1.f - t;
    bary[j] = t;
    const float d2 = dist2_at(p, a, b, c, bary[0], bary[1], bary[2]);
    if (d2 < best.dist2) {
      best.dist2 = d2;
      for (int k = 0; k < 3; ++k) best.bary[k] = bary[k];
    }
  }
  return best;
}

}  // namespace

TriangleHit closest_point_on_triangle(const float* p, const float* a, const float* b, const float* c) {
  float ab[3], ac[3], ap[3], bp[3], cp[3];
  sub3(b, a, ab);
  sub3(c, a, ac);
  sub3(p, a, ap);
  TriangleHit h;
  const float d1 = dot3(ab, ap), d2 = dot3(ac, ap);
  if (d1 <= 0.f && d2 <= 0.f) {  // vertex region a
    h.bary[0] = 1, h.bary[1] = 0, h.bary[2] = 0;
  } else {
    sub3(p, b, bp);
    const float d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    sub3(p, c, cp);
    const float d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    const float vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
    if (d3 >= 0.f && d4 <= d3) {  // vertex region b
      h.bary[0] = 0, h.bary[1] = 1, h.bary[2] = 0;
    } else if (d6 >= 0.f && d5 <= d6) {  // vertex region c
      h.bary[0] = 0, h.bary[1] = 0, h.bary[2] = 1;
    } else if (vc <= 0.f && d1 >= 0.f && d3 <= 0.f) {  // edge ab
      const float t = d1 / (d1 - d3);
      h.bary[0] = 1 - t, h.bary[1] = t, h.bary[2] = 0;
    } else if (vb <= 0.f && d2 >= 0.f && d6 <= 0.f) {  // edge ac
      const float t = d2 / (d2 - d6);
      h.bary[0] = 1 - t, h.bary[1] = 0, h.bary[2] = t;
    } else if (va <= 0.f && (d4 - d3) >= 0.f && (d5 - d6) >= 0.f) {  // edge bc
      const float t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
      h.bary[0] = 0, h.bary[1] = 1 - t, h.bary[2] = t;
    } else {  // face interior
      const float denom = va + vb + vc;
      if (!(denom > 0.f) || !std::isfinite(denom)) return degenerate(p, a, b, c);
      const float v = vb / denom, w = vc / denom;
      h.bary[0] = 1 - v - w, h.bary[1] = v, h.bary[2] = w;
    }
  }
  for (float& x : h.bary) x = x < 0.f ? 0.f : x;  // rounding can leave -1e-8
  h.dist2 = dist2_at(p, a, b, c, h.bary[0], h.bary[1], h.bary[2]);
  if (!std::isfinite(h.dist2)) return degenerate(p, a, b, c);
  return h;
}

}  // namespace skirt::field
