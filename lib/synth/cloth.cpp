// cloth.cpp: the XPBD garment solver (see cloth.hpp).
#include "synth/cloth.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "base/error.hpp"

namespace skirt::synth {

ClothSolver::ClothSolver(const Garment& garment, const ClothParams& params) : g_(garment), p_(params) {
  require(p_.substeps >= 1 && p_.iterations >= 1 && p_.density > 0.f, ErrorCode::kInvalidArgument,
          "ClothParams: substeps, iterations and density must be positive");
  const int V = garment.num_vertices();
  x_ = garment.rest;
  prev_ = x_;
  vel_.assign(x_.size(), 0.f);
  // Lumped masses: a third of each incident triangle's area.
  std::vector<float> mass(V, 0.f);
  for (size_t f = 0; f < garment.faces.size(); f += 3) {
    const float* a = &x_[garment.faces[f] * 3];
    const float* b = &x_[garment.faces[f + 1] * 3];
    const float* c = &x_[garment.faces[f + 2] * 3];
    float u[3], v[3];
    for (int k = 0; k < 3; ++k) u[k] = b[k] - a[k], v[k] = c[k] - a[k];
    const float cx = u[1] * v[2] - u[2] * v[1], cy = u[2] * v[0] - u[0] * v[2], cz = u[0] * v[1] - u[1] * v[0];
    const float area = 0.5f * std::sqrt(cx * cx + cy * cy + cz * cz);
    for (int k = 0; k < 3; ++k) mass[garment.faces[f + k]] += area * p_.density / 3.f;
  }
  w_.resize(V);
  for (int v = 0; v < V; ++v) w_[v] = mass[v] > 0.f ? 1.f / mass[v] : 0.f;
  pin_of_.assign(V, -1);
  for (size_t i = 0; i < garment.pins.size(); ++i) {
    pin_of_[garment.pins[i]] = static_cast<int>(i);
    w_[garment.pins[i]] = 0.f;
  }
  // Edges (stretch) and opposite-vertex pairs across interior edges (bending), in a fixed order.
  std::map<std::pair<int, int>, std::vector<int>> edge_opp;
  for (size_t f = 0; f < garment.faces.size(); f += 3)
    for (int e = 0; e < 3; ++e) {
      const int a = garment.faces[f + e], b = garment.faces[f + (e + 1) % 3], c = garment.faces[f + (e + 2) % 3];
      edge_opp[{std::min(a, b), std::max(a, b)}].push_back(c);
    }
  auto add = [&](int a, int b, float compliance) {
    float d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += (x_[a * 3 + k] - x_[b * 3 + k]) * (x_[a * 3 + k] - x_[b * 3 + k]);
    if (w_[a] + w_[b] <= 0.f) return;
    ca_.push_back(a);
    cb_.push_back(b);
    rest_.push_back(std::sqrt(d2));
    comp_.push_back(compliance);
  };
  for (auto& [e, opp] : edge_opp) add(e.first, e.second, p_.stretch_compliance);
  for (auto& [e, opp] : edge_opp)
    if (opp.size() == 2) add(opp[0], opp[1], p_.bend_compliance);
}

void ClothSolver::bounds(float lo[3], float hi[3]) const {
  for (int k = 0; k < 3; ++k) lo[k] = 1e30f, hi[k] = -1e30f;
  for (size_t i = 0; i < x_.size(); ++i) lo[i % 3] = std::min(lo[i % 3], x_[i]), hi[i % 3] = std::max(hi[i % 3], x_[i]);
}

void ClothSolver::translate(const float d[3]) {
  for (size_t i = 0; i < x_.size(); ++i) x_[i] += d[i % 3], prev_[i] += d[i % 3];
}

void ClothSolver::step_frame(float dt, const std::vector<float>& pin_start, const std::vector<float>& pin_end,
                             const std::vector<Collision>& colliders) {
  const int V = num_vertices();
  require(pin_start.size() == g_.pins.size() * 3 && pin_end.size() == pin_start.size(), ErrorCode::kInvalidSize,
          "ClothSolver::step_frame: pin arrays must hold pins*3 floats");
  require(dt > 0.f && std::isfinite(dt), ErrorCode::kInvalidArgument, "ClothSolver::step_frame: dt must be positive");
  const int S = p_.substeps;
  const float h = dt / S;
  const float damp = std::exp(-p_.damping * h);
  const int C = num_constraints();
  if (hints_.size() != colliders.size()) {
    hints_.assign(colliders.size(), std::vector<int>(V, -1));
    clear_.assign(colliders.size(), std::vector<float>(V, 0.f));
  }
  for (auto& c : clear_) std::fill(c.begin(), c.end(), 0.f);  // colliders changed: query everything once
  for (int s = 0; s < S; ++s) {
    const float t = static_cast<float>(s + 1) / S, t_prev = static_cast<float>(s) / S;
    // Predict.
    // Serial on purpose: a fork/join per substep costs more than it saves on a few thousand vertices.
    for (int v = 0; v < V; ++v) {
      float* x = &x_[v * 3];
      float* vel = &vel_[v * 3];
      for (int k = 0; k < 3; ++k) prev_[v * 3 + k] = x[k];
      const int pin = pin_of_[v];
      if (pin >= 0) {
        for (int k = 0; k < 3; ++k) x[k] = (1.f - t) * pin_start[pin * 3 + k] + t * pin_end[pin * 3 + k];
        continue;
      }
      vel[1] -= p_.gravity * h;
      float sp2 = 0;
      for (int k = 0; k < 3; ++k) vel[k] *= damp, sp2 += vel[k] * vel[k];
      if (sp2 > p_.max_speed * p_.max_speed) {
        const float r = p_.max_speed / std::sqrt(sp2);
        for (int k = 0; k < 3; ++k) vel[k] *= r;
      }
      for (int k = 0; k < 3; ++k) x[k] += vel[k] * h;
    }
    // Constraints (Gauss-Seidel; one Lagrange multiplier step per pass since λ restarts every substep).
    const float inv_h2 = 1.f / (h * h);
    for (int it = 0; it < p_.iterations; ++it) {
      for (int c = 0; c < C; ++c) {
        const int a = ca_[c], b = cb_[c];
        float d[3];
        for (int k = 0; k < 3; ++k) d[k] = x_[a * 3 + k] - x_[b * 3 + k];
        const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (len < 1e-9f) continue;
        const float wsum = w_[a] + w_[b] + comp_[c] * inv_h2;
        const float dl = -(len - rest_[c]) / wsum;
        for (int k = 0; k < 3; ++k) {
          const float g = d[k] / len * dl;
          x_[a * 3 + k] += w_[a] * g;
          x_[b * 3 + k] -= w_[b] * g;
        }
      }
    }
    // Collisions with friction against each collider, at the substep's end time.
    for (int v = 0; v < V; ++v) {
      if (pin_of_[v] >= 0) continue;
      float* x = &x_[v * 3];
      float moved = 0.f;
      for (int k = 0; k < 3; ++k) moved += (x[k] - prev_[v * 3 + k]) * (x[k] - prev_[v * 3 + k]);
      moved = std::sqrt(moved);
      for (size_t ci = 0; ci < colliders.size(); ++ci) {
        const Collision& col = colliders[ci];
        // Skip the query while neither the vertex nor any collider vertex can have closed the gap.
        float& clear = clear_[ci][v];
        clear -= moved + col.mesh->max_motion() / S;
        if (clear > 0.f) continue;
        const ColliderHit hit = col.mesh->query(x, t, hints_[ci][v]);
        hints_[ci][v] = hit.face;
        clear = (hit.found ? hit.dist : col.mesh->radius()) - col.thickness;
        if (!hit.found || hit.dist >= col.thickness) continue;
        const float pen = col.thickness - hit.dist;
        for (int k = 0; k < 3; ++k) x[k] += pen * hit.normal[k];
        // Friction: cancel (static) or reduce (kinetic) the tangential motion relative to the surface.
        float q0[3];
        col.mesh->point_at(hit, t_prev, q0);
        float rel[3];
        for (int k = 0; k < 3; ++k) rel[k] = (x[k] - prev_[v * 3 + k]) - (hit.point[k] - q0[k]);
        const float rn = rel[0] * hit.normal[0] + rel[1] * hit.normal[1] + rel[2] * hit.normal[2];
        float tan[3];
        for (int k = 0; k < 3; ++k) tan[k] = rel[k] - rn * hit.normal[k];
        const float tl = std::sqrt(tan[0] * tan[0] + tan[1] * tan[1] + tan[2] * tan[2]);
        if (tl > 1e-12f) {
          const float f = std::min(1.f, p_.friction * pen / tl);
          for (int k = 0; k < 3; ++k) x[k] -= f * tan[k];
        }
      }
    }
    // Velocities from positions.
    const float inv_h = 1.f / h;
    for (int v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) vel_[v * 3 + k] = (x_[v * 3 + k] - prev_[v * 3 + k]) * inv_h;
  }
}

}  // namespace skirt::synth
