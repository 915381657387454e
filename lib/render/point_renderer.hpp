// point_renderer.hpp: a deterministic software point renderer (host C++, OpenMP over image tiles) for
// previews and report pages: every point is a screen-space disk whose world radius comes from the
// point spacing, depth-tested in a z-buffer, shaded by normal colour or Lambert.
//
// How a frame is made:
//  1. Project the points; a splat's pixel radius is focal * radius / depth (radius per point with
//     local_spacing) (at least 0.75 px so each
//     point covers the pixel it falls in; at most 1/8 of the image so a point at the camera cannot
//     flood it). With normals a splat's depth follows its tangent plane (clamped to +-radius), so
//     neighbouring splats of one surface meet at about the surface depth.
//  2. Visibility: the nearest splat depth per pixel.
//  3. With normals: the normals of all splats within `blend_depth * radius` of that depth are summed
//     per pixel with weights (1 - d^2 / r^2), in fixed point (integer sums are order-independent);
//     the sum's direction is the pixel's normal.
//  4. Hole filling: a pixel that sees a farther surface (or the background) while nearer pixels enclose
//     it on 3 of 4 sides within twice the median splat radius takes their depth and normals.
//  5. Shading per pixel; without normals a covered pixel gets the flat albedo.
// Splats are rasterised per 16x16 tile, each tile owned by one thread, and the later passes write each
// pixel from one thread, so there are no races; every step is independent of the order of the points:
// the same set in any order, on any number of threads, gives the same bytes.
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "render/camera.hpp"
#include "render/image.hpp"

namespace skirt::render {

struct RenderOptions {
  // Output size; 0 takes the camera's. A non-zero size must equal the camera's (its framing and
  // focal length depend on it).
  int width = 0, height = 0;
  // kNormalColor: rgb = n * 0.5 + 0.5 of the world-space normal, as the SkiRT/POP reference colours
  // its PLY files (io::normal_colors). kLambert: albedo * (ambient + (1 - ambient) * |n . l|),
  // two-sided so inside-out or inconsistent normals still read as a surface.
  enum Shading { kNormalColor, kLambert } shading = kNormalColor;
  // Splat radius = point_spacing * radius_scale (world units). With hole filling, 2 closes the gaps
  // of randomly spread (scan-like) samples at 512 px; less leaves holes, more blurs detail.
  float radius_scale = 2.f;
  // Nearest-neighbour spacing of the points; 0 estimates it (estimate_point_spacing). Pass the same
  // value to several renders of one set (a turntable) to save the estimate.
  float point_spacing = 0.f;
  // Splats at each point's own spacing: radius = radius_scale * (the point's kNN radius, mean distance
  // to its 4 nearest; local_spacing.hpp), clamped to [0.25, 4] x point_spacing, so dense regions keep
  // their detail and sparse ones are drawn at their own (larger) spacing.
  bool local_spacing = false;
  // Splats within blend_depth * radius behind the front-most one at a pixel are blended into it.
  float blend_depth = 1.f;
  // Fill pixels that see a farther surface or the background through a small gap between splats
  // (see frame_buffers.hpp: enclosed on 3 of 4 sides within twice the median splat radius).
  bool fill_holes = true;
  std::array<float, 3> background{1.f, 1.f, 1.f};  // rgb in [0, 1]
  std::array<float, 3> albedo{0.8f, 0.8f, 0.8f};   // rgb in [0, 1]; also the flat colour without normals
  // Direction towards the light in camera space (x right, y up, z towards the viewer), so the light
  // turns with a turntable camera; (0, 0, 1) is a headlight.
  std::array<float, 3> light_dir{0.f, 0.f, 1.f};
  float ambient = 0.2f;  // in [0, 1]
};

// Renders n points (xyz interleaved, world units) with optional per-point normals (null: flat albedo,
// for either shading; normals need not be unit length; a zero normal counts as none). Points that are
// not finite or not in front of the camera are skipped. The image is opaque RGBA. Throws
// kInvalidArgument for a null xyz with n > 0, a bad camera, a size that differs from the camera's, or
// options out of range.
Image render_points(const float* xyz, const float* normals, size_t n, const Camera& camera,
                    const RenderOptions& options = {});
// The same for vectors; `normals` may be empty. Throws kInvalidSize unless xyz.size() is a multiple of 3
// and normals is empty or as long as xyz.
Image render_points(const std::vector<float>& xyz, const std::vector<float>& normals, const Camera& camera,
                    const RenderOptions& options = {});

}  // namespace skirt::render
