// capi_points.cpp: rendering points to RGBA/PNG and writing PLY files through the C API.
#include <cstddef>
#include <cstring>

#include "capi_internal.hpp"
#include "io/ply.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/point_renderer.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

namespace {
skirt::render::Image render(const float* pts, const float* nrm, size_t n, const skirt_render_options* o) {
  need(pts, "points");
  if (n == 0) skirt::fail(ErrorCode::kInvalidSize, "no points to render");
  need_count(n, "count");
  need_finite(pts, 3 * n, "points");
  if (nrm) need_finite(nrm, 3 * n, "normals");
  int w = 512, h = 512;
  float yaw = 0;
  bool lambert = false, local = false;
  if (o) {
    check_struct(o->struct_size, offsetof(skirt_render_options, local_spacing), "skirt_render_options");
    w = o->width, h = o->height, yaw = o->yaw_degrees, lambert = o->lambert != 0;
    if (o->struct_size >= offsetof(skirt_render_options, local_spacing) + sizeof(int32_t))
      local = o->local_spacing != 0;
  }
  if (w < 8 || h < 8 || w > 8192 || h > 8192)
    skirt::fail(ErrorCode::kInvalidArgument, "image size must be in [8, 8192]");
  const auto cam = skirt::render::frame_points(pts, n, yaw, w, h);
  skirt::render::RenderOptions ro;
  ro.shading = lambert ? skirt::render::RenderOptions::kLambert : skirt::render::RenderOptions::kNormalColor;
  ro.local_spacing = local;
  return skirt::render::render_points(pts, nrm, n, cam, ro);
}
}  // namespace

extern "C" {

SKIRT_API void skirt_render_options_init(skirt_render_options* o) {
  if (!zero_init(o)) return;
  o->width = o->height = 512;
}

SKIRT_API skirt_status skirt_render_points(const float* pts, const float* nrm, size_t n, const skirt_render_options* o,
                                           uint8_t* rgba, size_t capacity) {
  return guard(nullptr, [&] {
    need(rgba, "rgba");
    const auto img = render(pts, nrm, n, o);
    need_capacity(capacity, img.rgba.size(), "skirt_render_points: rgba buffer holds", "bytes");
    std::memcpy(rgba, img.rgba.data(), img.rgba.size());
  });
}

SKIRT_API skirt_status skirt_render_png(const float* pts, const float* nrm, size_t n, const skirt_render_options* o,
                                        const char* path) {
  return guard(nullptr, [&] {
    need(path, "path");
    skirt::render::save_png(path, render(pts, nrm, n, o));
  });
}

SKIRT_API skirt_status skirt_ply_read(const char* path, float* pts, float* nrm, size_t capacity, size_t* count,
                                      int32_t* has_normals) {
  return guard(nullptr, [&] {
    need(path, "path");
    need(count, "count");
    const auto d = skirt::io::read_ply(path);
    *count = d.num_points();
    if (has_normals) *has_normals = d.has_normals ? 1 : 0;  // the header's declaration, also for 0 points
    if (pts || nrm) {
      need_capacity(capacity, d.positions.size(), "skirt_ply_read: buffers hold");
      if (pts) std::memcpy(pts, d.positions.data(), d.positions.size() * sizeof(float));
      if (nrm) {
        if (d.normals.empty())
          std::memset(nrm, 0, d.positions.size() * sizeof(float));
        else
          std::memcpy(nrm, d.normals.data(), d.normals.size() * sizeof(float));
      }
    }
  });
}

SKIRT_API skirt_status skirt_ply_write(const char* path, const float* pts, const float* nrm, size_t n) {
  return guard(nullptr, [&] {
    need(path, "path");
    need(pts, "points");
    need_count(n, "count");
    need_finite(pts, 3 * n, "points");
    if (nrm) need_finite(nrm, 3 * n, "normals");
    skirt::io::PlyData d;
    d.positions.assign(pts, pts + 3 * n);
    if (nrm) {
      d.normals.assign(nrm, nrm + 3 * n);
      d.colors = skirt::io::normal_colors(d.normals);
    }
    skirt::io::write_ply(path, d);
  });
}

}  // extern "C"
