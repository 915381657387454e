// collider.hpp: a moving triangle mesh the cloth collides with (the posed body, or an inner garment
// layer). Within one frame its vertices move linearly from a start to an end position; a uniform grid
// holds every triangle's swept, inflated box, so one cell lookup finds every triangle within `radius`
// of a point at any time in the frame. Queries return the closest point, its barycentric coordinates
// and a signed distance whose sign comes from the interpolated vertex normals (negative = inside).
// On an open mesh (a garment layer) a closest point on a boundary edge or vertex is no contact unless
// the point lies clearly in front of or behind the surface: beyond the rim there is no "inside".
#pragma once

#include <cstdint>
#include <vector>

namespace skirt::synth {

struct ColliderHit {
  bool found = false;  // a triangle within the search radius exists
  int face = -1;
  float bary[3] = {1, 0, 0};
  float point[3] = {0, 0, 0};   // closest point at the query time
  float normal[3] = {0, 1, 0};  // unit interpolated normal there
  float dist = 0.f;             // signed distance (negative inside)
};

// Exact closest point of p on triangle abc (Ericson §5.1.5): squared distance, barycentrics in `bary`.
float closest_point_on_triangle(const float* p, const float* a, const float* b, const float* c, float bary[3]);

class MeshCollider {
 public:
  // `radius`: the largest distance a query needs to see (contact search radius, metres).
  explicit MeshCollider(float radius = 0.03f) : radius_(radius) {}

  // Sets the frame's start and end vertex positions (V*3 each, same mesh) and rebuilds the grid.
  // Vertex normals are computed from the faces (counter-clockwise = outward).
  // Faces whose swept box lies entirely outside the optional region of interest (roi = lo[3], hi[3])
  // are left out of the grid.
  void set_frame(const std::vector<float>& start, const std::vector<float>& end, const std::vector<int>& faces,
                 const float* roi = nullptr);

  // Closest triangle to p at time t in [0, 1] of the frame, among those within `radius`. `hint` (a
  // face index or -1, e.g. the previous answer for this point) is tested first to prune the rest.
  ColliderHit query(const float* p, float t, int hint = -1) const;
  // Positions of the collider at time t (start/end blend) of the barycentric point of a hit.
  void point_at(const ColliderHit& hit, float t, float out[3]) const;

  float radius() const { return radius_; }
  // The largest distance a vertex of the gridded faces moves during the frame.
  float max_motion() const { return max_motion_; }
  int num_faces() const { return static_cast<int>(faces_.size() / 3); }

 private:
  float radius_;
  float max_motion_ = 0.f;
  std::vector<float> v0_, v1_, n0_, n1_;
  std::vector<int> faces_;
  std::vector<unsigned char> rim_;  // F: bit e = edge (e, e+1) is a boundary edge; bit 3+k = corner k on the rim
  std::vector<float> boxes_;        // F*6 swept boxes (lo, hi); grid cells hold them inflated by radius
  float origin_[3] = {0, 0, 0};
  float cell_ = 0.03f;
  int dims_[3] = {0, 0, 0};
  std::vector<uint32_t> cell_start_;  // CSR over cells
  std::vector<int> cell_faces_;
};

}  // namespace skirt::synth
