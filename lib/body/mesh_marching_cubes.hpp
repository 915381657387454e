// mesh_marching_cubes.hpp: marching cubes on a regular scalar grid, topologically consistent (closed,
// edge-manifold output when the grid boundary is outside), with our own case table built at start-up.
#pragma once

#include <vector>

namespace skirt::body {

// Samples of a scalar field at origin + h*(i, j, k); values[i + nx*(j + ny*k)]. Negative is inside.
struct ScalarGrid {
  int nx = 0, ny = 0, nz = 0;
  float origin[3] = {0.f, 0.f, 0.f};
  float h = 1.f;
  std::vector<float> values;
};

// An indexed triangle mesh: v is V*3 positions, f is F*3 counter-clockwise (seen from outside) triangles.
struct TriMesh {
  std::vector<float> v;
  std::vector<int> f;
  int num_vertices() const { return static_cast<int>(v.size() / 3); }
  int num_faces() const { return static_cast<int>(f.size() / 3); }
};

// Polygonises the zero level set of grid, normals pointing towards positive values. Every face of a cube
// whose corners alternate in sign is split so that its negative corners stay apart, the same choice for
// both cubes sharing it, so the result has no cracks. A vertex sits on a grid edge (linear interpolation,
// kept a little away from the edge's ends so no triangle has coincident corners). Throws skirt::Error if
// the grid is smaller than 2x2x2 or values has the wrong size.
TriMesh marching_cubes(const ScalarGrid& grid);

}  // namespace skirt::body
