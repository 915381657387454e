// camera.cpp: pinhole camera validation and projection set-up, and the bounding-box framing used for
// front views and turntables.
#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "base/error.hpp"

namespace skirt::render {

namespace {

constexpr float kPi = 3.14159265358979f;

void check_size(const char* who, int width, int height) {
  // 2^26 pixels (8192 x 8192) keeps the renderer's buffers (28 bytes a pixel) under 2 GB.
  require(width > 0 && height > 0 && static_cast<int64_t>(width) * height <= (int64_t{1} << 26),
          ErrorCode::kInvalidArgument,
          std::string(who) + ": image size must be positive and at most 2^26 pixels (got " + std::to_string(width) +
              "x" + std::to_string(height) + ")");
}

void check_fov(const char* who, float fov) {
  require(fov > 0.f && fov < 180.f, ErrorCode::kInvalidArgument,
          std::string(who) + ": fov_y_degrees must be in (0, 180) (got " + std::to_string(fov) + ")");
}

struct Box {
  Vec3 lo, hi;
};

Box bounding_box(const char* who, const float* xyz, size_t n) {
  require(xyz != nullptr || n == 0, ErrorCode::kInvalidArgument, std::string(who) + ": xyz is null");
  const float inf = std::numeric_limits<float>::infinity();
  Box b{{inf, inf, inf}, {-inf, -inf, -inf}};
  for (size_t i = 0; i < n; ++i) {
    const float* p = xyz + 3 * i;
    if (!finite3(p)) continue;
    for (int k = 0; k < 3; ++k) {
      b.lo[k] = std::min(b.lo[k], p[k]);
      b.hi[k] = std::max(b.hi[k], p[k]);
    }
  }
  require(b.lo[0] <= b.hi[0], ErrorCode::kInvalidArgument,
          std::string(who) + ": no finite point among " + std::to_string(n) + " to frame");
  return b;
}

// Direction from the target towards the camera at a yaw about +y (yaw 0: +z).
Vec3 yaw_direction(float yaw_degrees) {
  const float a = yaw_degrees * kPi / 180.f;
  return {std::sin(a), 0.f, std::cos(a)};
}

// Smallest distance from the box centre along `dir` at which all 8 corners lie inside the view
// pyramid shrunk by the margin. The pyramid is convex, so the whole box (and every point) does too.
float required_distance(const Box& b, const Vec3& dir, int width, int height, const FramingOptions& o) {
  const Vec3 c = scale(add(b.lo, b.hi), 0.5f);
  const Vec3 forward = scale(dir, -1.f);
  const Vec3 right = normalized(cross(forward, Vec3{0.f, 1.f, 0.f}));
  const Vec3 up = cross(right, forward);
  const float extent = norm(sub(b.hi, b.lo));
  if (!(extent > 0.f)) return 1.f;
  const float tan_y = std::tan(0.5f * o.fov_y_degrees * kPi / 180.f) * (1.f - 2.f * o.margin);
  const float tan_x = tan_y * static_cast<float>(width) / static_cast<float>(height);
  float d = 0.f;
  for (int k = 0; k < 8; ++k) {
    const Vec3 corner{k & 1 ? b.hi[0] : b.lo[0], k & 2 ? b.hi[1] : b.lo[1], k & 4 ? b.hi[2] : b.lo[2]};
    const Vec3 off = sub(corner, c);
    const float toward = dot(off, dir);  // how much nearer the camera than the centre
    // depth = d - toward must satisfy |x| <= tan_x * depth, |y| <= tan_y * depth, and stay positive.
    d = std::max({d, toward + std::abs(dot(off, right)) / tan_x, toward + std::abs(dot(off, up)) / tan_y,
                  toward + 1e-3f * extent});
  }
  return d;
}

void check_framing(const char* who, int width, int height, const FramingOptions& o) {
  check_size(who, width, height);
  check_fov(who, o.fov_y_degrees);
  require(o.margin >= 0.f && o.margin <= 0.45f, ErrorCode::kInvalidArgument,
          std::string(who) + ": margin must be in [0, 0.45] (got " + std::to_string(o.margin) + ")");
}

Camera make_camera(const Box& b, const Vec3& dir, float distance, int width, int height, const FramingOptions& o) {
  Camera cam;
  cam.target = scale(add(b.lo, b.hi), 0.5f);
  cam.position = add(cam.target, scale(dir, distance));
  cam.up = {0.f, 1.f, 0.f};
  cam.fov_y_degrees = o.fov_y_degrees;
  cam.width = width;
  cam.height = height;
  return cam;
}

}  // namespace

ViewTransform ViewTransform::from(const Camera& camera) {
  check_size("camera", camera.width, camera.height);
  check_fov("camera", camera.fov_y_degrees);
  require(finite3(camera.position.data()) && finite3(camera.target.data()) && finite3(camera.up.data()),
          ErrorCode::kInvalidArgument, "camera: position, target and up must be finite");
  const Vec3 forward = normalized(sub(camera.target, camera.position));
  require(norm(forward) > 0.f, ErrorCode::kInvalidArgument, "camera: position and target coincide");
  const Vec3 side = cross(forward, normalized(camera.up));
  require(norm(side) > 1e-6f, ErrorCode::kInvalidArgument, "camera: up is zero or parallel to the view direction");
  ViewTransform v;
  v.origin = camera.position;
  v.forward = forward;
  v.right = normalized(side);
  v.up = cross(v.right, forward);
  v.width = camera.width;
  v.height = camera.height;
  v.cx = 0.5f * static_cast<float>(camera.width);
  v.cy = 0.5f * static_cast<float>(camera.height);
  v.focal_px = v.cy / std::tan(0.5f * camera.fov_y_degrees * kPi / 180.f);
  return v;
}

Camera frame_points(const float* xyz, size_t n, float yaw_degrees, int width, int height,
                    const FramingOptions& options) {
  check_framing("frame_points", width, height, options);
  require(std::isfinite(yaw_degrees), ErrorCode::kInvalidArgument, "frame_points: yaw_degrees is not finite");
  const Box b = bounding_box("frame_points", xyz, n);
  const Vec3 dir = yaw_direction(yaw_degrees);
  return make_camera(b, dir, required_distance(b, dir, width, height, options), width, height, options);
}

Camera frame_points(const std::vector<float>& xyz, float yaw_degrees, int width, int height,
                    const FramingOptions& options) {
  require(xyz.size() % 3 == 0, ErrorCode::kInvalidSize, "frame_points: xyz size is not a multiple of 3");
  return frame_points(xyz.data(), xyz.size() / 3, yaw_degrees, width, height, options);
}

std::vector<Camera> turntable_cameras(const float* xyz, size_t n, int frames, int width, int height,
                                      float start_yaw_degrees, const FramingOptions& options) {
  check_framing("turntable_cameras", width, height, options);
  require(frames >= 1, ErrorCode::kInvalidArgument,
          "turntable_cameras: frames must be at least 1 (got " + std::to_string(frames) + ")");
  require(std::isfinite(start_yaw_degrees), ErrorCode::kInvalidArgument,
          "turntable_cameras: start_yaw_degrees is not finite");
  const Box b = bounding_box("turntable_cameras", xyz, n);
  std::vector<Vec3> dirs(frames);
  float distance = 0.f;
  for (int k = 0; k < frames; ++k) {
    dirs[k] = yaw_direction(start_yaw_degrees + 360.f * static_cast<float>(k) / static_cast<float>(frames));
    distance = std::max(distance, required_distance(b, dirs[k], width, height, options));
  }
  std::vector<Camera> cams;
  cams.reserve(frames);
  for (const Vec3& dir : dirs) cams.push_back(make_camera(b, dir, distance, width, height, options));
  return cams;
}

}  // namespace skirt::render
