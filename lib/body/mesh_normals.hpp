// mesh_normals.hpp: per-vertex normals of a triangle mesh (area-weighted face normals, normalised).
#pragma once

#include <vector>

namespace skirt::body {

// v: V*3 positions, f: F*3 counter-clockwise triangles. n is resized to V*3. A vertex with no
// non-degenerate incident face gets (0, 0, 0). Throws skirt::Error on an out-of-range index.
void compute_vertex_normals(const std::vector<float>& v, const std::vector<int>& f, std::vector<float>& n);

}  // namespace skirt::body
