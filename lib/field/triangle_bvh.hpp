// triangle_bvh.hpp: a bounding-volume hierarchy over a triangle mesh for exact closest-point
// queries (branch and bound on box distance), plus the brute-force search it is checked against.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "field/closest_point.hpp"

namespace skirt::field {

struct MeshHit {
  int face = -1;              // index of the closest face (-1 if the mesh is empty)
  float dist2 = 3.4e38f;      // squared distance to it
  float bary[3] = {1, 0, 0};  // barycentric coordinates of the foot point on that face
};

class TriangleBvh {
 public:
  // vertices: V*3 floats, faces: F*3 vertex indices (validated: throws kInvalidArgument when out of range).
  TriangleBvh(const std::vector<float>& vertices, const std::vector<int>& faces);

  // Exact closest face to p. `hint` (a face index, or -1) seeds the search bound: its distance is a
  // valid upper bound, so a neighbouring query's answer prunes most of the tree.
  MeshHit closest(const float* p, int hint = -1) const;

  // The same answer by testing every face (the reference for tests).
  MeshHit closest_brute_force(const float* p) const;

  int num_faces() const { return static_cast<int>(faces_.size() / 3); }
  size_t num_nodes() const { return nodes_.size(); }

 private:
  struct Node {
    float lo[3], hi[3];
    int32_t first;  // leaf: first index into order_; inner: index of the left child (right = left + 1)
    int32_t count;  // leaf: number of faces (> 0); inner: 0
  };
  void build(int self, int begin, int end, const std::vector<float>& centroids);
  void test_face(const float* p, int f, MeshHit& best) const;

  std::vector<float> verts_;
  std::vector<int> faces_;
  std::vector<int> order_;  // face indices, permuted so every leaf owns a contiguous range
  std::vector<Node> nodes_;
};

}  // namespace skirt::field
