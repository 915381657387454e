// cloth.hpp: a position-based cloth solver (XPBD, "small steps": many substeps, one constraint pass
// each) for one garment: stretch (every edge) and bending (the two vertices opposite each interior edge)
// distance constraints with compliance, gravity, velocity damping, pins that follow skinned body points,
// and collisions with friction against moving triangle meshes (the body, inner garment layers).
// Deterministic: constraints and vertices are processed serially in a fixed order.
#pragma once

#include <vector>

#include "synth/collider.hpp"
#include "synth/garment.hpp"

namespace skirt::synth {

struct ClothParams {
  int substeps = 16;                 // per frame
  int iterations = 3;                // constraint passes per substep (1 stretches heavy skirts ~1.5x)
  float stretch_compliance = 1e-7f;  // XPBD compliance (m/N) of the edge constraints
  float bend_compliance = 2e-3f;     // of the cross-edge (bending) constraints
  float density = 0.18f;             // kg/m^2
  float damping = 0.8f;              // velocity damping (1/s)
  float friction = 0.3f;             // Coulomb coefficient against colliders
  float gravity = 9.81f;             // m/s^2, along -y
  float max_speed = 8.f;             // m/s, a safety clamp
};

struct Collision {
  const MeshCollider* mesh = nullptr;
  float thickness = 0.006f;  // keep vertices this far outside
};

class ClothSolver {
 public:
  ClothSolver(const Garment& garment, const ClothParams& params);

  // Advances one frame of `dt` seconds. Pins move linearly from pin_start to pin_end (pins.size()*3
  // each); colliders move over the same frame (their set_frame spans it).
  void step_frame(float dt, const std::vector<float>& pin_start, const std::vector<float>& pin_end,
                  const std::vector<Collision>& colliders);

  // Moves the whole cloth rigidly (used to place the rest garment at the motion's start).
  void translate(const float d[3]);

  const std::vector<float>& positions() const { return x_; }
  int num_vertices() const { return static_cast<int>(x_.size() / 3); }
  int num_constraints() const { return static_cast<int>(rest_.size()); }
  // The bounding box of the current positions (lo[3], hi[3]).
  void bounds(float lo[3], float hi[3]) const;

 private:
  const Garment& g_;
  ClothParams p_;
  std::vector<float> x_, prev_, vel_, w_;
  std::vector<int> pin_of_;                // vertex -> pin index or -1
  std::vector<int> ca_, cb_;               // constraint endpoints
  std::vector<float> rest_, comp_;         // rest lengths, compliance
  std::vector<std::vector<int>> hints_;    // per collider and vertex: the last closest face
  std::vector<std::vector<float>> clear_;  // per collider and vertex: distance it may still move freely
};

}  // namespace skirt::synth
