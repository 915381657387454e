// test_body_chain.hpp: a tiny synthetic BodyModel for the body tests: four boxes stacked on a 4-joint
// chain along +y (root at the origin), each box side a 4×4 quad grid with its own cell in a UV atlas,
// blended weights near each joint, a joint regressor that reproduces the joints exactly, two shape
// directions (height stretch, girth) and small deterministic pose blend shapes.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::test {

inline body::BodyModel make_chain_body(bool pose_blend_shapes = true) {
  body::BodyModel m;
  m.name = "chain";
  const int J = 4, n = 4;
  const float seg = 0.3f, hx = 0.1f, hz = 0.08f;
  m.num_joints = J;
  m.parents = {-1, 0, 1, 2};
  m.joint_names = {"root", "j1", "j2", "j3"};
  std::vector<std::vector<int>> bottom(J);  // vertices on each box's bottom side (regressor support)
  // Side k: outward axis, two tangents with t1 × t2 = normal.
  const float N[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  const float T1[6][3] = {{0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const float T2[6][3] = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 0}, {1, 0, 0}};
  for (int b = 0; b < J; ++b) {
    const float cy = seg * b + seg / 2, h[3] = {hx, seg / 2, hz};
    for (int s = 0; s < 6; ++s) {
      const int base = static_cast<int>(m.vertices.size() / 3), cell = b * 6 + s;
      const float u0 = (cell % 6) / 6.f + 0.01f, v0 = (cell / 6) / 4.f + 0.01f, du = 1 / 6.f - 0.02f,
                  dv = 0.25f - 0.02f;
      for (int i = 0; i <= n; ++i) {
        for (int k = 0; k <= n; ++k) {
          const float a = 2.f * i / n - 1.f, c = 2.f * k / n - 1.f;
          float p[3];
          for (int d = 0; d < 3; ++d) p[d] = (N[s][d] + T1[s][d] * a + T2[s][d] * c) * h[d] + (d == 1 ? cy : 0.f);
          for (int d = 0; d < 3; ++d) m.vertices.push_back(p[d]);
          m.uvs.push_back(u0 + du * i / n);
          m.uvs.push_back(v0 + dv * k / n);
          if (s == 3) bottom[b].push_back(base + i * (n + 1) + k);
          // Weights: the lowest quarter of a box blends linearly into its parent joint.
          std::vector<float> w(J, 0.f);
          const float t = (p[1] - seg * b) / seg;
          if (b > 0 && t < 0.25f) {
            w[b - 1] = 0.5f * (1.f - t / 0.25f);
            w[b] = 1.f - w[b - 1];
          } else {
            w[b] = 1.f;
          }
          m.weights.insert(m.weights.end(), w.begin(), w.end());
        }
      }
      for (int i = 0; i < n; ++i) {
        for (int k = 0; k < n; ++k) {
          const int i00 = base + i * (n + 1) + k, i10 = i00 + (n + 1), i01 = i00 + 1, i11 = i10 + 1;
          for (int q : {i00, i10, i11, i00, i11, i01}) m.faces.push_back(q);
        }
      }
    }
  }
  m.num_vertices = static_cast<int>(m.vertices.size() / 3);
  m.uv_faces = m.faces;  // one uv per vertex
  const int V = m.num_vertices;
  m.joint_regressor.assign(static_cast<size_t>(J) * V, 0.f);
  for (int j = 0; j < J; ++j)
    for (int v : bottom[j]) m.joint_regressor[static_cast<size_t>(j) * V + v] = 1.f / bottom[j].size();
  m.rest_joints.assign(J * 3, 0.f);
  for (int j = 0; j < J; ++j) m.rest_joints[j * 3 + 1] = seg * j;
  m.num_shape = 2;
  m.shapedirs.resize(static_cast<size_t>(V) * 3 * 2);
  for (int v = 0; v < V; ++v) {
    for (int d = 0; d < 3; ++d) {
      m.shapedirs[(v * 3 + d) * 2 + 0] = d == 1 ? 0.1f * m.vertices[v * 3 + 1] : 0.f;
      m.shapedirs[(v * 3 + d) * 2 + 1] = d == 1 ? 0.f : 0.2f * m.vertices[v * 3 + d];
    }
  }
  if (pose_blend_shapes) {
    m.num_pose_basis = 9 * (J - 1);
    m.posedirs.resize(static_cast<size_t>(V) * 3 * m.num_pose_basis);
    for (size_t i = 0; i < m.posedirs.size(); ++i) m.posedirs[i] = 1e-3f * std::sin(0.37f * i + 1.f);
  }
  return m;
}

}  // namespace skirt::test
