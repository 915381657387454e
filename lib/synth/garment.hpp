// garment.hpp: procedural garments around the body's rest pose. Skirts and the dress are ring meshes
// (a cone/tube hanging from the waist, one continuous surface around both legs, flaring below the
// hips); the T-shirt, the jacket and the trousers are offsets of the body's own surface region (so the
// trousers branch into one tube per leg and the tops have sleeves). The jacket is the loose non-skirt
// case: it stands off the body by up to 6 cm and its hem hangs free over the hips, below the crotch line. Each garment
// carries its pins (vertices attached to skinned body points) and the data the scan sampler needs (cap triangles that
// close its openings).
#pragma once

#include <string>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::synth {

enum class OutfitKind { kShortSkirt, kLongSkirt, kLongDress, kTshirtTrousers, kJacketTrousers };

const char* outfit_name(OutfitKind kind);
// "short_skirt", "long_skirt", "long_dress", "tshirt_trousers", "jacket_trousers"; throws kInvalidArgument otherwise.
OutfitKind parse_outfit(const std::string& name);

struct Garment {
  std::string name;                // "short_skirt", "long_skirt", "long_dress", "tshirt", "jacket", "trousers"
  std::vector<float> rest;         // V*3 rest positions around the body in the neutral stance (motion.hpp)
  std::vector<int> faces;          // F*3, counter-clockwise seen from outside (normals point away from the body)
  std::vector<int> pins;           // vertices attached to the body
  std::vector<float> pin_weights;  // pins.size()*J skinning weights (of the nearest body vertex)
  std::vector<float> pin_rest;     // pins.size()*3 canonical (zero-pose) positions: target = Σ_j w_j A_j pin_rest
  std::vector<int> cap_faces;      // C*3 triangles closing the openings; index V+k = the centre of opening k
  std::vector<std::vector<int>> openings;  // boundary vertices of each opening (centre = their mean)
  float thickness = 0.006f;                // the solver keeps vertices this far outside colliders
  bool skirt = false;                      // a skirt-like surface (the between-legs checks apply)

  int num_vertices() const { return static_cast<int>(rest.size() / 3); }
  int num_faces() const { return static_cast<int>(faces.size() / 3); }
};

struct Outfit {
  OutfitKind kind = OutfitKind::kShortSkirt;
  std::vector<Garment> garments;  // simulation order: inner layers first (trousers before the top)
};

// Builds the outfit around `model` posed in the neutral stance (neutral_pose, arms at the sides). `resolution` scales
// the vertex counts (1 = defaults: about 2-5k vertices per garment). Deterministic. Throws kInvalidArgument for a model
// without SMPL joint names or a resolution outside [0.3, 3].
Outfit make_outfit(const body::BodyModel& model, OutfitKind kind, float resolution = 1.f);

// Closes the openings of `g` given current vertex positions `v` (V*3): returns the positions of the
// V vertices followed by one centre per opening, and `tris` (garment faces + cap faces) indexing them.
void closed_surface(const Garment& g, const std::vector<float>& v, std::vector<float>& points, std::vector<int>& tris);

// Mesh helpers shared by the garment builders and tests.
// Connected components over faces (vertex-sharing); returns the number of components.
int count_components(int num_vertices, const std::vector<int>& faces);
// Boundary vertex groups: boundary edges (used by one face) grouped by shared vertices.
std::vector<std::vector<int>> boundary_groups(int num_vertices, const std::vector<int>& faces);

}  // namespace skirt::synth
