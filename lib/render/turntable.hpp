// turntable.hpp: N renders of a point set around the vertical (y) axis at one camera distance, for
// spinning previews (e.g. an animated strip or a grid of views on a report page).
#pragma once

#include <cstddef>
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/point_renderer.hpp"

namespace skirt::render {

// Frame k looks from yaw start_yaw_degrees + 360 k / frames (turntable_cameras). Images are
// width x height; options.width/height must be 0 or equal to them. The point spacing is estimated
// once for all frames unless options.point_spacing is set. Throws as turntable_cameras/render_points.
std::vector<Image> render_turntable(const float* xyz, const float* normals, size_t n, int frames, int width, int height,
                                    const RenderOptions& options = {}, float start_yaw_degrees = 0.f,
                                    const FramingOptions& framing = {});

}  // namespace skirt::render
