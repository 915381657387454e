// inside_mask.hpp: which voxels of a grid lie inside a closed, outward-oriented triangle mesh, by the
// winding number along every x grid line (signed crossings of the line with the faces). Overlapping
// closed parts are fine (inside = winding > 0); open meshes give a best-effort answer.
#pragma once

#include <cstdint>
#include <vector>

#include "field/field_grid.hpp"

namespace skirt::field {

// One byte per voxel ([nz][ny][nx]): 1 inside, 0 outside.
std::vector<uint8_t> inside_mask(const std::vector<float>& vertices, const std::vector<int>& faces,
                                 const GridSpec& grid);

}  // namespace skirt::field
