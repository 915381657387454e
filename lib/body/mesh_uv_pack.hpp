// mesh_uv_pack.hpp: packing of rectangular boxes (UV charts' bounding boxes) into the unit square at
// the largest common scale, each box upright or turned by 90 degrees.
#pragma once

#include <utility>
#include <vector>

namespace skirt::body {

struct PackedBox {
  double x = 0, y = 0;  // lower-left corner of the scaled box in [0,1]^2
  bool turned = false;  // rotated by +90 degrees: occupies h x w
};

// boxes: (width, height) per box; a box of zero size is skipped (left at x = y = 0). Returns the
// largest scale s (found by bisection over several orderings and placement rules) at which all boxes,
// scaled by s, fit into [0,1]^2 with at least `margin` between boxes and around the square; placed
// receives one entry per box. Deterministic. Throws skirt::Error(kInvalidArgument) if the margins alone
// do not fit.
double pack_boxes(const std::vector<std::pair<double, double>>& boxes, double margin, std::vector<PackedBox>& placed);

}  // namespace skirt::body
