// mesh_file.hpp: writing a reconstructed mesh (positions, vertex normals, triangles) as binary PLY or
// Wavefront OBJ, picked by the file's extension; both writers go through a temp file and a rename.
#pragma once

#include <string>
#include <vector>

#include "body/mesh_marching_cubes.hpp"

namespace skirt::mesh {

// Writes m to path (.ply or .obj, case-insensitive); normals (V*3) may be empty (computed then).
// Throws kInvalidArgument for another extension, kIo when the file cannot be written.
void write_mesh(const std::string& path, const body::TriMesh& m, const std::vector<float>& normals = {});

}  // namespace skirt::mesh
