// procedural_skinning.cpp: implementation of the weights and the regressor (double accumulation,
// fixed iteration order, so results are bit-identical run to run).
#include "body/procedural_skinning.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "body/mesh_ops.hpp"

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

// Positive coefficients a_i = w_i exp(l.(v_i - joint)) / Z with sum a_i v_i = joint (maximum-entropy
// coordinates): Newton on the convex log Z(l). False if the joint is not inside the shell's hull.
bool max_entropy_coefficients(const TriMesh& m, const std::vector<int>& idx, const std::vector<double>& w,
                              const double* joint, std::vector<double>& coef) {
  const size_t n = idx.size();
  std::vector<Eigen::Vector3d> d(n);
  for (size_t q = 0; q < n; ++q)
    for (int k = 0; k < 3; ++k) d[q][k] = m.v[3 * idx[q] + k] - joint[k];
  Eigen::Vector3d lambda = Eigen::Vector3d::Zero();
  coef.assign(n, 0.0);
  auto evaluate = [&](const Eigen::Vector3d& l, Eigen::Vector3d& g, Eigen::Matrix3d& h) {
    double top = -1e300;
    for (size_t q = 0; q < n; ++q) top = std::max(top, l.dot(d[q]));
    double z = 0;
    for (size_t q = 0; q < n; ++q) z += coef[q] = w[q] * std::exp(l.dot(d[q]) - top);
    g.setZero(), h.setZero();
    for (size_t q = 0; q < n; ++q) {
      coef[q] /= z;
      g += coef[q] * d[q];
      h += coef[q] * d[q] * d[q].transpose();
    }
    h -= g * g.transpose();
    return std::log(z) + top;  // log Z
  };
  Eigen::Vector3d g;
  Eigen::Matrix3d h;
  double f = evaluate(lambda, g, h);
  for (int it = 0; it < 100; ++it) {
    if (g.norm() < 1e-12) return true;
    const Eigen::Vector3d step = h.ldlt().solve(g);
    // Backtracking keeps the objective decreasing (it is unbounded below if the joint is outside).
    double t = 1;
    Eigen::Vector3d g2;
    Eigen::Matrix3d h2;
    double f2 = evaluate(lambda - step, g2, h2);
    while (f2 > f - 1e-4 * t * g.dot(step) && t > 1e-8) {
      t *= 0.5;
      f2 = evaluate(lambda - t * step, g2, h2);
    }
    lambda -= t * step, f = f2, g = g2, h = h2;
    if (lambda.norm() > 1e6) return false;
  }
  return g.norm() < 1e-8;  // 10 nm: far below float resolution of the joints
}

// a = w + W A^T (A W A^T)^-1 (b - A w) with A = [x; y; z; 1]: the smallest w-weighted change that makes
// sum a_i v_i = joint and sum a_i = 1 (may go slightly negative).
void affine_coefficients(const TriMesh& m, const std::vector<int>& idx, const std::vector<double>& w,
                         const double* joint, std::vector<double>& coef) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  Eigen::Vector4d Aw = Eigen::Vector4d::Zero();
  for (size_t q = 0; q < idx.size(); ++q) {
    const Eigen::Vector4d a(m.v[3 * idx[q]], m.v[3 * idx[q] + 1], m.v[3 * idx[q] + 2], 1.0);
    M += w[q] * a * a.transpose();
    Aw += w[q] * a;
  }
  const Eigen::Vector4d b(joint[0], joint[1], joint[2], 1.0);
  const Eigen::Vector4d lambda = M.fullPivLu().solve(b - Aw);
  coef.resize(idx.size());
  for (size_t q = 0; q < idx.size(); ++q) {
    const Eigen::Vector4d a(m.v[3 * idx[q]], m.v[3 * idx[q] + 1], m.v[3 * idx[q] + 2], 1.0);
    coef[q] = w[q] * (1.0 + a.dot(lambda));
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
    std::vector<double> coef;
    if (!max_entropy_coefficients(m, idx, w, jp, coef)) affine_coefficients(m, idx, w, jp, coef);
    double acc[3] = {0, 0, 0};
    for (size_t q = 0; q < idx.size(); ++q) {
      const int i = idx[q];
      const float c = float(coef[q]);
      reg[size_t(j) * nv + i] = c;
      for (int k = 0; k < 3; ++k) acc[k] += double(c) * m.v[3 * i + k];
    }
    for (int k = 0; k < 3; ++k) rest_joints[3 * j + k] = float(acc[k]);
    if (idx.size() < 4)
      fail(ErrorCode::kInternal, "procedural_joint_regressor: too few vertices around joint " + std::to_string(j));
  }
  return reg;
}

}  // namespace skirt::body
