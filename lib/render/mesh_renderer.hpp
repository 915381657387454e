// mesh_renderer.hpp: a software triangle renderer for report pages and previews (host C++): z-buffered
// triangles with vertex normals interpolated per pixel, shaded like the point renderer (normal colour
// or Lambert, the same RenderOptions), so a mesh and the points it came from can be shown side by side
// from one camera.
#pragma once

#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/point_renderer.hpp"

namespace skirt::render {

// Renders a triangle mesh (v: V*3, f: F*3 indices, normals: V*3 or empty for flat face normals).
// Triangles with a corner behind the camera or not finite are skipped; both sides are drawn. Uses
// options' shading, background, albedo, light and ambient (splat options are ignored). Throws
// kInvalidArgument for an out-of-range index, a bad camera or options, kInvalidSize for array sizes.
Image render_mesh(const std::vector<float>& v, const std::vector<int>& f, const std::vector<float>& normals,
                  const Camera& camera, const RenderOptions& options = {});

}  // namespace skirt::render
