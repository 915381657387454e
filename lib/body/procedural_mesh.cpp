// procedural_mesh.cpp: the grid is symmetric about x = 0 (no sample on the mid-plane, so the mirrored
// halves come out mirrored), spaced so that a trial pass predicts the vertex count (count ~ 1/h^2).
#include "body/procedural_mesh.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "body/mesh_ops.hpp"
#include "body/mesh_topology.hpp"

namespace skirt::body {
namespace {

TriMesh polygonise(const ProceduralShape& s, float h) {
  ScalarGrid g;
  g.h = h;
  const float margin = 2.5f * h;
  const float half_x = std::max(std::fabs(s.lo.x), std::fabs(s.hi.x)) + margin;
  g.nx = 2 * static_cast<int>(std::ceil(half_x / h + 0.5f));
  g.ny = static_cast<int>(std::ceil((s.hi.y - s.lo.y + 2 * margin) / h)) + 1;
  g.nz = static_cast<int>(std::ceil((s.hi.z - s.lo.z + 2 * margin) / h)) + 1;
  g.origin[0] = -0.5f * (g.nx - 1) * h;
  g.origin[1] = s.lo.y - margin;
  g.origin[2] = s.lo.z - margin;
  g.values.resize(size_t(g.nx) * g.ny * g.nz);
  size_t idx = 0;
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i)
        g.values[idx++] = s.sdf(g.origin[0] + h * i, g.origin[1] + h * j, g.origin[2] + h * k);
  return keep_largest_component(marching_cubes(g));
}

// Newton steps onto the zero level set along the (finite-difference) gradient.
void project_to_surface(const ProceduralShape& s, std::vector<float>& v, float eps, int steps) {
  for (size_t i = 0; i < v.size(); i += 3)
    for (int it = 0; it < steps; ++it) {
      const float x = v[i], y = v[i + 1], z = v[i + 2];
      const float f = s.sdf(x, y, z);
      const float gx = (s.sdf(x + eps, y, z) - s.sdf(x - eps, y, z)) / (2 * eps);
      const float gy = (s.sdf(x, y + eps, z) - s.sdf(x, y - eps, z)) / (2 * eps);
      const float gz = (s.sdf(x, y, z + eps) - s.sdf(x, y, z - eps)) / (2 * eps);
      const float g2 = gx * gx + gy * gy + gz * gz;
      if (g2 < 1e-8f) break;
      const float step = f / g2;
      v[i] -= step * gx, v[i + 1] -= step * gy, v[i + 2] -= step * gz;
    }
}

}  // namespace

TriMesh make_procedural_mesh(const ProceduralShape& shape, int target_vertices) {
  // Trial pass at a coarse spacing, then the spacing that should give target_vertices.
  const float h0 = 0.03f * shape.scale;
  const TriMesh trial = polygonise(shape, h0);
  const float h = h0 * std::sqrt(float(trial.num_vertices()) / float(target_vertices));
  TriMesh m = polygonise(shape, h);
  const auto nbrs = vertex_neighbors(m.f, m.num_vertices());
  taubin_smooth(m.v, nbrs, 6);
  project_to_surface(shape, m.v, 1e-4f * shape.scale, 3);
  taubin_smooth(m.v, nbrs, 2);
  const MeshTopology topo = analyse_topology(m.f, m.num_vertices());
  if (!topo.closed_manifold() || topo.euler != 2)
    fail(ErrorCode::kInternal,
         "make_procedural_mesh: polygonised body is not a closed sphere-like manifold (boundary " +
             std::to_string(topo.boundary_edges) + ", non-manifold edges " + std::to_string(topo.nonmanifold_edges) +
             ", components " + std::to_string(topo.components) + ", Euler " + std::to_string(topo.euler) + ")");
  return m;
}

}  // namespace skirt::body
