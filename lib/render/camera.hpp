// camera.hpp: the perspective pinhole camera of the point renderer, its world-to-pixel projection,
// and framing helpers that place a camera so that a point set fills the image (front view at a yaw
// about the vertical axis, and turntables of N such views at one common distance).
//
// Conventions: world y is up; yaw 0 looks from +z towards -z, yaw 90 from +x towards -x. Pixel
// (i, j) is column i, row j, row 0 at the top; its centre is at (i + 0.5, j + 0.5) in the continuous
// pixel coordinates that project() returns, so the image centre is (width / 2, height / 2).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "render/vec3.hpp"

namespace skirt::render {

struct Camera {
  Vec3 position{0.f, 0.f, 1.f};
  Vec3 target{0.f, 0.f, 0.f};     // the look-at point, projected to the image centre
  Vec3 up{0.f, 1.f, 0.f};         // any vector not parallel to the view direction
  float fov_y_degrees = 30.f;     // vertical field of view, in (0, 180)
  int width = 512, height = 512;  // pixels, at most 2^26 in all
};

// A validated camera reduced to what projection needs: an orthonormal basis (right, up, forward into
// the scene) and the focal length in pixels.
struct ViewTransform {
  Vec3 origin, right, up, forward;
  float focal_px = 0.f;  // (height / 2) / tan(fov_y / 2)
  float cx = 0.f, cy = 0.f;
  int width = 0, height = 0;

  // Throws kInvalidArgument for a bad size or field of view, position == target, or an up vector
  // parallel to the view direction (the message names the field).
  static ViewTransform from(const Camera& camera);

  // Camera-space coordinates: x right, y up, depth along forward (positive in front of the camera).
  Vec3 to_camera(const float* p) const {
    const Vec3 d{p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]};
    return {dot(d, right), dot(d, up), dot(d, forward)};
  }
  // Continuous pixel coordinates of a camera-space point with depth > 0.
  void to_pixel(const Vec3& c, float* sx, float* sy) const {
    *sx = cx + focal_px * c[0] / c[2];
    *sy = cy - focal_px * c[1] / c[2];
  }
};

// How the framing helpers place the camera.
struct FramingOptions {
  float margin = 0.05f;        // fraction of the width/height kept free on each side, in [0, 0.45]
  float fov_y_degrees = 30.f;  // vertical field of view of the cameras made
};

// A camera at yaw `yaw_degrees` about the vertical axis through the centre of the points' bounding
// box, looking at that centre with y up, at the smallest distance where every corner of the box (and
// so every point) projects inside the image minus the margin. Non-finite points are ignored. A set
// with no extent gets distance 1. Throws kInvalidArgument for a null array, no finite point, or bad
// sizes/options.
Camera frame_points(const float* xyz, size_t n, float yaw_degrees, int width, int height,
                    const FramingOptions& options = {});
Camera frame_points(const std::vector<float>& xyz, float yaw_degrees, int width, int height,
                    const FramingOptions& options = {});

// `frames` cameras evenly spaced in yaw (start_yaw_degrees + 360 k / frames), all looking at the box
// centre from the same distance (the largest that frame_points would pick over those yaws), so the
// subject keeps its size as it turns. Throws as frame_points, and kInvalidArgument for frames < 1.
std::vector<Camera> turntable_cameras(const float* xyz, size_t n, int frames, int width, int height,
                                      float start_yaw_degrees = 0.f, const FramingOptions& options = {});

}  // namespace skirt::render
