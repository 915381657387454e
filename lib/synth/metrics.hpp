// metrics.hpp: checks of a simulated frame, shared by the tests and the benchmark report: cloth
// penetration into the body (exact closest distance, inside/outside by ray parity, independent of the
// solver's normal-based sign), triangle stretch against the rest garment, and horizontal slices of a
// garment (closed loops and whether they enclose given points, e.g. both legs of a skirt).
#pragma once

#include <vector>

#include "synth/garment.hpp"

namespace skirt::synth {

struct PenetrationStats {
  int vertices = 0;
  int inside_beyond_tolerance = 0;  // signed distance < -tolerance
  float fraction_ok = 1.f;          // share of vertices with signed distance >= -tolerance
  float min_signed_distance = 0.f;  // metres (the deepest vertex; search radius 0.1 m)
  float median_distance = 0.f;      // of |distance|
};

// Signed distances of `points` (N*3) to the closed body mesh; tolerance in metres.
PenetrationStats penetration(const std::vector<float>& body_vertices, const std::vector<int>& body_faces,
                             const std::vector<float>& points, float tolerance = 0.005f);

struct StretchStats {
  float max_area_ratio = 1.f;  // current / rest triangle area, the largest
  float p99_area_ratio = 1.f;  // its 99th percentile
  float max_edge_ratio = 1.f;  // current / rest edge length, the largest
};
StretchStats stretch(const Garment& garment, const std::vector<float>& vertices);

struct SliceResult {
  std::vector<std::vector<float>> loops;  // closed polylines, x/z pairs
  int open_chains = 0;                    // chains that end on the mesh boundary
};
// Intersects the mesh with the plane y = height.
SliceResult slice(const std::vector<float>& vertices, const std::vector<int>& faces, float height);
// Even-odd point-in-polygon on an x/z loop.
bool loop_contains(const std::vector<float>& loop_xz, float x, float z);

}  // namespace skirt::synth
