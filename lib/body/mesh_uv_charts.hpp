// mesh_uv_charts.hpp: a UV atlas from a face segmentation into disk-shaped charts: each chart is first
// mapped by Floater's mean-value (Tutte) embedding with its boundary on an ellipse (bijective, no flipped
// triangles), then relaxed by free-boundary ARAP while it stays one-to-one, so charts keep their true
// size (a common texel density); the charts are turned to their tightest boxes and skyline-packed in
// [0,1]^2.
#pragma once

#include <vector>

namespace skirt::body {

// Where a chart lies: its vertices are unrolled around the line origin + t*axis, starting from ref (a
// unit vector orthogonal to axis). This only picks the ellipse's aspect and how the boundary's extreme
// points map onto it for the initial embedding.
struct ChartFrame {
  float origin[3] = {0, 0, 0};
  float axis[3] = {0, 1, 0};
  float ref[3] = {0, 0, 1};
};

struct UvAtlas {
  std::vector<float> uvs;       // T*2 in [0,1]^2
  std::vector<int> uv_faces;    // F*3, indices into uvs
  std::vector<int> face_chart;  // F
  int num_charts = 0;
};

// v: V*3, f: F*3 (counter-clockwise seen from outside); face_chart: F labels in [0, frames.size()).
// margin: the gap kept between packed charts and around the square, in UV units. Throws
// skirt::Error(kInternal) naming the chart if a chart is not a topological disk.
UvAtlas build_uv_atlas(const std::vector<float>& v, const std::vector<int>& f, const std::vector<int>& face_chart,
                       const std::vector<ChartFrame>& frames, float margin);

}  // namespace skirt::body
