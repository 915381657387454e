// turntable.cpp: turntable rendering on top of turntable_cameras and render_points.
#include "render/turntable.hpp"

#include "base/error.hpp"
#include "render/point_spacing.hpp"

namespace skirt::render {

std::vector<Image> render_turntable(const float* xyz, const float* normals, size_t n, int frames, int width, int height,
                                    const RenderOptions& options, float start_yaw_degrees,
                                    const FramingOptions& framing) {
  const std::vector<Camera> cams = turntable_cameras(xyz, n, frames, width, height, start_yaw_degrees, framing);
  RenderOptions o = options;
  if (o.point_spacing == 0.f) o.point_spacing = estimate_point_spacing(xyz, n);
  // A set without spacing (one distinct point) keeps 0 and so gets minimal splats in every frame.
  std::vector<Image> images;
  images.reserve(cams.size());
  for (const Camera& cam : cams) images.push_back(render_points(xyz, normals, n, cam, o));
  return images;
}

}  // namespace skirt::render
