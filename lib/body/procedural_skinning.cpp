// procedural_skinning.cpp: implementation of the weights and the regressor (double accumulation,
// fixed iteration order, so results are bit-identical run to run).
#include "body/procedural_skinning.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "body/mesh_ops.hpp"
#include "runtime/error.hpp"

namespace skirt::body {
namespace {

constexpr int kJ = kProceduralJoints;

float segment_distance(const ShapeBone& b, const float* p) {
  const float bx = b.b.x - b.a.x, by = b.b.y - b.a.y, bz = b.b.z - b.a.z;
  const float px = p[0] - b.a.x, py = p[1] - b.a.y, pz = p[2] - b.a.z;
  const float l2 = bx * bx + by * by + bz * bz;
  float t = l2 > 0 ? (px * bx + py * by + pz * bz) / l2 : 0.f;
  t = std::min(1.f, std::max(0.f, t));
  const float dx = px - t * bx, dy = py - t * by, dz = pz - t * bz;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

bool is_left_leg(int j) { return j == 1 || j == 4 || j == 7 || j == 10; }
bool is_right_leg(int j) { return j == 2 || j == 5 || j == 8 || j == 11; }

// Whether joint j may influence a vertex at x (leg joints stay on their own side of x = 0).
bool allowed(int j, float x) { return !((is_left_leg(j) && x <= 0) || (is_right_leg(j) && x >= 0)); }

// Leg joints fade out towards the mid-plane (zero at x = 0, full beyond `width`), so the crotch is
// carried by the pelvis instead of switching from one hip to the other between neighbouring vertices.
double leg_fade(int j, float x, float width) {
  if (!is_left_leg(j) && !is_right_leg(j)) return 1.0;
  if (!allowed(j, x)) return 0.0;
  const double t = std::min(1.0, std::fabs(x) / double(width));
  return t * t * (3 - 2 * t);
}

void normalise_rows(std::vector<double>& w, int nv) {
  for (int i = 0; i < nv; ++i) {
    double s = 0;
    for (int j = 0; j < kJ; ++j) s += w[size_t(i) * kJ + j];
    for (int j = 0; j < kJ; ++j) w[size_t(i) * kJ + j] /= s;
  }
}

}  // namespace

std::vector<float> procedural_skinning_weights(const ProceduralShape& shape, const TriMesh& m) {
  const int nv = m.num_vertices();
  const double tau = 0.012 * shape.scale;
  std::vector<double> w(size_t(nv) * kJ, 0.0);
  for (int i = 0; i < nv; ++i) {
    float d[kJ];
    std::fill(d, d + kJ, 1e9f);
    for (const auto& b : shape.bones) d[b.joint] = std::min(d[b.joint], segment_distance(b, &m.v[3 * i]));
    float dmin = 1e9f;
    for (int j = 0; j < kJ; ++j)
      if (allowed(j, m.v[3 * i])) dmin = std::min(dmin, d[j]);
    for (int j = 0; j < kJ; ++j)
      if (allowed(j, m.v[3 * i])) w[size_t(i) * kJ + j] = std::exp(-(d[j] - dmin) / tau);
  }
  normalise_rows(w, nv);
  // Diffusion: each pass averages a vertex with the mean of its neighbours.
  const auto nbrs = vertex_neighbors(m.f, nv);
  std::vector<double> next(w.size());
  const float fade = 0.05f * shape.scale;
  for (int pass = 0; pass < 24; ++pass) {
    for (int i = 0; i < nv; ++i) {
      for (int j = 0; j < kJ; ++j) {
        double s = 0;
        for (int n : nbrs[i]) s += w[size_t(n) * kJ + j];
        const double v = 0.5 * w[size_t(i) * kJ + j] + 0.5 * s / nbrs[i].size();
        next[size_t(i) * kJ + j] = v * leg_fade(j, m.v[3 * i], fade);
      }
    }
    w.swap(next);
    normalise_rows(w, nv);
  }
  for (double& x : w)
    if (x < 0.03) x = 0;
  normalise_rows(w, nv);
  return std::vector<float>(w.begin(), w.end());
}

std::vector<float> procedural_joint_regressor(const ProceduralShape& shape, const TriMesh& m,
                                              std::vector<float>& rest_joints) {
  const int nv = m.num_vertices();
  std::vector<float> reg(size_t(kJ) * nv, 0.f);
  rest_joints.assign(3 * kJ, 0.f);
  for (int j = 0; j < kJ; ++j) {
    const double jp[3] = {shape.joints[j].x, shape.joints[j].y, shape.joints[j].z};
    std::vector<double> d(nv);
    double dmin = 1e300;
    for (int i = 0; i < nv; ++i) {
      double s = 0;
      for (int k = 0; k < 3; ++k) s += (m.v[3 * i + k] - jp[k]) * (m.v[3 * i + k] - jp[k]);
      d[i] = std::sqrt(s);
      dmin = std::min(dmin, d[i]);
    }
    // Shell: vertices up to 1.6x the nearest distance plus 1 cm (at least 5 cm), falling off quadratically.
    const double band = std::max(1.6 * dmin + 0.01 * shape.scale, 0.05 * shape.scale);
    std::vector<int> idx;
    std::vector<double> w;
    for (int i = 0; i < nv; ++i)
      if (d[i] < band) {
        const double r = (d[i] - dmin) / (band - dmin);
        idx.push_back(i);
        w.push_back(1.0 - r * r);
      }
    double ws = 0;
    for (double x : w) ws += x;
    for (double& x : w) x /= ws;
    // a = w + W A^T (A W A^T)^-1 (b - A w) with A = [x; y; z; 1]: the smallest w-weighted change
    // that makes sum a_i v_i = joint and sum a_i = 1.
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    Eigen::Vector4d Aw = Eigen::Vector4d::Zero();
    for (size_t q = 0; q < idx.size(); ++q) {
      const Eigen::Vector4d a(m.v[3 * idx[q]], m.v[3 * idx[q] + 1], m.v[3 * idx[q] + 2], 1.0);
      M += w[q] * a * a.transpose();
      Aw += w[q] * a;
    }
    const Eigen::Vector4d b(jp[0], jp[1], jp[2], 1.0);
    const Eigen::Vector4d lambda = M.fullPivLu().solve(b - Aw);
    double acc[3] = {0, 0, 0};
    for (size_t q = 0; q < idx.size(); ++q) {
      const int i = idx[q];
      const Eigen::Vector4d a(m.v[3 * i], m.v[3 * i + 1], m.v[3 * i + 2], 1.0);
      const float coef = float(w[q] * (1.0 + a.dot(lambda)));
      reg[size_t(j) * nv + i] = coef;
      for (int k = 0; k < 3; ++k) acc[k] += double(coef) * m.v[3 * i + k];
    }
    for (int k = 0; k < 3; ++k) rest_joints[3 * j + k] = float(acc[k]);
    if (idx.size() < 4)
      fail(ErrorCode::kInternal, "procedural_joint_regressor: too few vertices around joint " + std::to_string(j));
  }
  return reg;
}

}  // namespace skirt::body
