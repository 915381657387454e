// vec3.hpp: the few 3-vector operations the renderer needs (float triples as std::array), kept
// header-only and internal to lib/render.
#pragma once

#include <array>
#include <cmath>

namespace skirt::render {

using Vec3 = std::array<float, 3>;

inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 scale(const Vec3& a, float s) { return {a[0] * s, a[1] * s, a[2] * s}; }
inline float dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline float norm(const Vec3& a) { return std::sqrt(dot(a, a)); }
// a / |a|, or the zero vector when |a| is zero or not finite.
inline Vec3 normalized(const Vec3& a) {
  const float l = norm(a);
  return l > 0.f && std::isfinite(l) ? scale(a, 1.f / l) : Vec3{0.f, 0.f, 0.f};
}
inline bool finite3(const float* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

}  // namespace skirt::render
