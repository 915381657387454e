// mesh_ops.hpp: small triangle-mesh utilities used to build the procedural body: vertex adjacency,
// edge-connected face components, keeping one component, and Taubin smoothing.
#pragma once

#include <vector>

#include "body/mesh_marching_cubes.hpp"

namespace skirt::body {

// Sorted, de-duplicated neighbour lists of every vertex (through face edges).
std::vector<std::vector<int>> vertex_neighbors(const std::vector<int>& f, int num_vertices);

// Per-face component id (faces joined through shared edges), numbered 0.. in order of first face.
std::vector<int> face_components(const std::vector<int>& f, int num_vertices, int* num_components = nullptr);

// Keeps only the component with the most faces (the first such on ties) and drops unused vertices,
// preserving the relative order of the kept vertices and faces.
TriMesh keep_largest_component(const TriMesh& m);

// Taubin lambda|mu smoothing with the uniform Laplacian: low-pass, nearly volume-preserving.
void taubin_smooth(std::vector<float>& v, const std::vector<std::vector<int>>& nbrs, int iterations,
                   float lambda = 0.5f, float mu = -0.53f);

}  // namespace skirt::body
