// test_field_support.hpp: a small synthetic body for the field tests (two closed cylinders as legs
// under a box-like pelvis cylinder, 3 joints: pelvis, left_hip (+x side), right_hip), built in code.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::test {

// Appends a closed cylinder along axis `axis` (0 = x, 1 = y) centred at c, from t0 to t1 along it.
// weight_fn(position) returns the vertex's J weights.
template <class WeightFn>
void add_cylinder(body::BodyModel& b, int axis, const float c[3], float t0, float t1, float r, int seg, int rings,
                  WeightFn weight_fn) {
  const int base = b.num_vertices;
  auto push = [&](float px, float py, float pz) {
    b.vertices.insert(b.vertices.end(), {px, py, pz});
    const std::vector<float> w = weight_fn(px, py, pz);
    b.weights.insert(b.weights.end(), w.begin(), w.end());
    ++b.num_vertices;
  };
  for (int i = 0; i <= rings; ++i) {
    const float t = t0 + (t1 - t0) * static_cast<float>(i) / rings;
    for (int s = 0; s < seg; ++s) {
      const float a = 6.2831853f * static_cast<float>(s) / seg;
      const float u = r * std::cos(a), v = r * std::sin(a);
      if (axis == 1)
        push(c[0] + u, t, c[2] + v);
      else
        push(t, c[1] + u, c[2] + v);
    }
  }
  const int cap0 = b.num_vertices;
  if (axis == 1)
    push(c[0], t0, c[2]), push(c[0], t1, c[2]);
  else
    push(t0, c[1], c[2]), push(t1, c[1], c[2]);
  // The vertex order above makes y-axis cylinders wind inward: flip them so every face is outward.
  auto tri = [&](int i, int j, int k) {
    if (axis == 1) std::swap(j, k);
    b.faces.insert(b.faces.end(), {i, j, k});
  };
  for (int i = 0; i < rings; ++i)
    for (int s = 0; s < seg; ++s) {
      const int a = base + i * seg + s, bb = base + i * seg + (s + 1) % seg;
      tri(a, bb, a + seg);
      tri(bb, bb + seg, a + seg);
    }
  for (int s = 0; s < seg; ++s) {
    tri(cap0, base + (s + 1) % seg, base + s);
    tri(cap0 + 1, base + rings * seg + s, base + rings * seg + (s + 1) % seg);
  }
}

// Legs: radius 6 cm at x = +-0.1 from y = -0.9 to -0.05 (an 8 cm gap between them); pelvis: a
// cylinder along x at y = 0, radius 0.12, x in [-0.17, 0.17]. Leg weights fade into the pelvis above
// y = -0.2.
inline body::BodyModel two_leg_body() {
  body::BodyModel b;
  b.name = "two-leg test body";
  b.num_joints = 3;
  b.parents = {-1, 0, 0};
  b.joint_names = {"pelvis", "left_hip", "right_hip"};
  const float left[3] = {0.1f, 0.f, 0.f}, right[3] = {-0.1f, 0.f, 0.f}, pelvis[3] = {0.f, 0.f, 0.f};
  auto leg_w = [](int hip) {
    return [hip](float, float y, float) {
      const float t = std::clamp((y + 0.2f) / 0.2f, 0.f, 1.f);  // 0 below y = -0.2, 1 at y = 0
      std::vector<float> w(3, 0.f);
      w[0] = t;
      w[hip] = 1.f - t;
      return w;
    };
  };
  add_cylinder(b, 1, left, -0.9f, -0.05f, 0.06f, 24, 20, leg_w(1));
  add_cylinder(b, 1, right, -0.9f, -0.05f, 0.06f, 24, 20, leg_w(2));
  add_cylinder(b, 0, pelvis, -0.17f, 0.17f, 0.12f, 24, 8, [](float, float, float) {
    return std::vector<float>{1.f, 0.f, 0.f};
  });
  return b;
}

}  // namespace skirt::test
