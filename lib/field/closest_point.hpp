// closest_point.hpp: exact closest point of a point to a triangle (Ericson, Real-Time Collision
// Detection §5.1.5), returning the squared distance and barycentric coordinates of the foot point.
#pragma once

namespace skirt::field {

struct TriangleHit {
  float dist2 = 0.f;          // squared Euclidean distance from the query to the foot point
  float bary[3] = {1, 0, 0};  // barycentric coordinates of the foot point (non-negative, sum 1)
};

// p, a, b, c are xyz triples. Degenerate (zero-area) triangles are handled through their edges.
TriangleHit closest_point_on_triangle(const float* p, const float* a, const float* b, const float* c);

}  // namespace skirt::field
