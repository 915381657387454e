// procedural_mesh.hpp: turns the procedural body's signed distance field into a closed triangle mesh
// of about the requested vertex count (marching cubes, largest component, Taubin smoothing, projection).
#pragma once

#include "body/mesh_marching_cubes.hpp"
#include "body/procedural_shape.hpp"

namespace skirt::body {

// Throws skirt::Error(kInternal) if the result is not a closed, oriented, connected manifold.
TriMesh make_procedural_mesh(const ProceduralShape& shape, int target_vertices);

}  // namespace skirt::body
