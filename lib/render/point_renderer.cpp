// point_renderer.cpp: splat projection, tile binning, z-buffer visibility, fixed-point normal blending,
// hole filling and shading for render_points (see the header for the method).
#include "render/point_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "base/error.hpp"
#include "render/frame_buffers.hpp"
#include "render/local_spacing.hpp"
#include "render/point_spacing.hpp"

namespace skirt::render {

namespace {

constexpr int kTile = 16;              // tiles of kTile x kTile pixels: the unit of work one thread owns
constexpr float kMinRadiusPx = 0.75f;  // > sqrt(0.5): a splat always covers the pixel it falls in
constexpr float kMaxRadiusFraction = 0.125f;
constexpr float kMinFacing = 0.05f;  // floor on |n . view| for the tangent-plane depth slope
constexpr double kFixed = 1 << 20;   // fixed-point scale of the weighted normals
constexpr int kMaxHoleReach = 8;     // pixels

struct Splat {
  float sx, sy;  // centre in continuous pixel coordinates
  float depth;   // camera-space depth of the point
  float r_px;    // radius in pixels
  float gx, gy;  // depth change per pixel along x and y (tangent plane), 0 without a normal
  Vec3 normal;   // unit world normal, or zero
  int x0, x1;    // first and last column covered
  int y0, y1;    // first and last row covered
};

struct Shade {
  RenderOptions::Shading shading;
  Vec3 light;  // world-space direction towards the light
  Vec3 albedo;
  float ambient;
};

// Rounds half up, like io::normal_colors' std::round on these non-negative values.
unsigned char to_byte(float c) { return static_cast<unsigned char>(std::clamp(c, 0.f, 1.f) * 255.f + 0.5f); }

void check_options(const RenderOptions& o, const ViewTransform& view) {
  require((o.width == 0 && o.height == 0) || (o.width == view.width && o.height == view.height),
          ErrorCode::kInvalidArgument,
          "render_points: RenderOptions size " + std::to_string(o.width) + "x" + std::to_string(o.height) +
              " differs from the camera's " + std::to_string(view.width) + "x" + std::to_string(view.height) +
              " (use 0x0 or frame the camera at the size wanted)");
  require(std::isfinite(o.radius_scale) && o.radius_scale > 0.f, ErrorCode::kInvalidArgument,
          "render_points: radius_scale must be positive");
  require(std::isfinite(o.point_spacing) && o.point_spacing >= 0.f, ErrorCode::kInvalidArgument,
          "render_points: point_spacing must be >= 0 (0 estimates it)");
  require(std::isfinite(o.blend_depth) && o.blend_depth >= 0.f, ErrorCode::kInvalidArgument,
          "render_points: blend_depth must be >= 0");
  require(o.ambient >= 0.f && o.ambient <= 1.f, ErrorCode::kInvalidArgument,
          "render_points: ambient must be in [0, 1]");
  require(o.shading == RenderOptions::kNormalColor || o.shading == RenderOptions::kLambert, ErrorCode::kInvalidArgument,
          "render_points: unknown shading");
  require(finite3(o.background.data()) && finite3(o.albedo.data()), ErrorCode::kInvalidArgument,
          "render_points: background and albedo must be finite");
  require(finite3(o.light_dir.data()) && norm(o.light_dir) > 0.f, ErrorCode::kInvalidArgument,
          "render_points: light_dir must be finite and non-zero");
}

// The splat of one point, or r_px = 0 when it is skipped (not finite, behind the camera, off-image).
Splat make_splat(const ViewTransform& v, const float* p, const float* n, float radius) {
  Splat s{};
  if (!finite3(p)) return s;
  const Vec3 c = v.to_camera(p);
  const float near = 1e-6f * (1.f + std::abs(c[2]));
  if (!(c[2] > near)) return s;
  v.to_pixel(c, &s.sx, &s.sy);
  s.depth = c[2];
  s.r_px = std::clamp(v.focal_px * radius / c[2], kMinRadiusPx,
                      std::max(kMinRadiusPx, kMaxRadiusFraction * static_cast<float>(std::max(v.width, v.height))));
  if (!(s.sx + s.r_px > 0.f && s.sx - s.r_px < v.width && s.sy + s.r_px > 0.f && s.sy - s.r_px < v.height)) {
    s.r_px = 0.f;
    return s;
  }
  s.x0 = std::max(0, static_cast<int>(std::ceil(s.sx - s.r_px - 0.5f)));
  s.x1 = std::min(v.width - 1, static_cast<int>(std::floor(s.sx + s.r_px - 0.5f)));
  s.y0 = std::max(0, static_cast<int>(std::ceil(s.sy - s.r_px - 0.5f)));
  s.y1 = std::min(v.height - 1, static_cast<int>(std::floor(s.sy + s.r_px - 0.5f)));
  if (s.x0 > s.x1 || s.y0 > s.y1) {
    s.r_px = 0.f;
    return s;
  }
  if (n != nullptr && finite3(n)) {
    s.normal = normalized(Vec3{n[0], n[1], n[2]});
    if (norm(s.normal) > 0.f) {
      const float nx = dot(s.normal, v.right), ny = dot(s.normal, v.up);
      float nz = dot(s.normal, v.forward);
      if (std::abs(nz) < kMinFacing) nz = nz < 0.f ? -kMinFacing : kMinFacing;
      const float g = c[2] / (v.focal_px * nz);
      s.gx = -nx * g;
      s.gy = ny * g;
    }
  }
  return s;
}

// Floor and ceiling to int without libm calls (arguments are pixel coordinates, far inside int range).
int floor_int(float v) {
  const int i = static_cast<int>(v);
  return i - (v < static_cast<float>(i));
}
int ceil_int(float v) {
  const int i = static_cast<int>(v);
  return i + (v > static_cast<float>(i));
}

// Rounds to the nearest integer, halves away from zero (no libm call, no dependence on rounding mode).
int64_t round_fixed(double v) { return static_cast<int64_t>(v + (v >= 0.0 ? 0.5 : -0.5)); }

struct Rect {
  int x0, x1, y0, y1;  // inclusive
};

// Calls f(x, y, d2_over_r2, depth) for every pixel of `tile` that the splat covers.
template <typename F>
void for_each_pixel(const Splat& s, const Rect& tile, float max_dz, F&& f) {
  const float r2 = s.r_px * s.r_px, inv_r2 = 1.f / r2;
  for (int y = std::max(tile.y0, s.y0); y <= std::min(tile.y1, s.y1); ++y) {
    const float dy = static_cast<float>(y) + 0.5f - s.sy;
    const float half = std::sqrt(std::max(0.f, r2 - dy * dy));
    const int x0 = std::max(tile.x0, ceil_int(s.sx - half - 0.5f));
    const int x1 = std::min(tile.x1, floor_int(s.sx + half - 0.5f));
    for (int x = x0; x <= x1; ++x) {
      const float dx = static_cast<float>(x) + 0.5f - s.sx;
      const float d2 = dx * dx + dy * dy;
      if (!(d2 < r2)) continue;
      const float dz = std::clamp(s.gx * dx + s.gy * dy, -max_dz, max_dz);
      f(x, y, d2 * inv_r2, s.depth + dz);
    }
  }
}

void shade_pixel(const Shade& sh, const int64_t* acc, bool covered, const RenderOptions& o, unsigned char* out) {
  Vec3 rgb;
  Vec3 n{0.f, 0.f, 0.f};
  if (covered) n = normalized(Vec3{static_cast<float>(acc[0]), static_cast<float>(acc[1]), static_cast<float>(acc[2])});
  if (!covered) {
    rgb = o.background;
  } else if (norm(n) == 0.f) {
    rgb = sh.albedo;  // no normals: flat colour
  } else if (sh.shading == RenderOptions::kNormalColor) {
    rgb = {n[0] * 0.5f + 0.5f, n[1] * 0.5f + 0.5f, n[2] * 0.5f + 0.5f};
  } else {
    rgb = scale(sh.albedo, sh.ambient + (1.f - sh.ambient) * std::abs(dot(n, sh.light)));
  }
  out[0] = to_byte(rgb[0]);
  out[1] = to_byte(rgb[1]);
  out[2] = to_byte(rgb[2]);
  out[3] = 255;
}

}  // namespace

Image render_points(const float* xyz, const float* normals, size_t n, const Camera& camera,
                    const RenderOptions& options) {
  require(xyz != nullptr || n == 0, ErrorCode::kInvalidArgument, "render_points: xyz is null");
  const ViewTransform view = ViewTransform::from(camera);
  check_options(options, view);
  const int W = view.width, H = view.height;

  const float spacing = options.point_spacing > 0.f ? options.point_spacing : estimate_point_spacing(xyz, n);
  const float radius = spacing * options.radius_scale;
  const float max_dz = radius, blend = options.blend_depth * radius;

  // 1. Project every point (independent per point); r_px = 0 marks the ones skipped.
  std::vector<float> local;
  if (options.local_spacing) {
    local = local_point_spacing(xyz, n);
    for (float& r : local) r = options.radius_scale * std::clamp(r, 0.25f * spacing, 4.f * spacing);
  }
  std::vector<Splat> projected(n);
  const long ln = static_cast<long>(n);
#pragma omp parallel for schedule(static)
  for (long i = 0; i < ln; ++i) {
    projected[i] =
        make_splat(view, xyz + 3 * i, normals ? normals + 3 * i : nullptr, local.empty() ? radius : local[i]);
  }

  // Bin copies of the splats by the tiles they touch (counting sort), so that each tile reads its
  // splats from contiguous memory. The order within a tile does not matter: every step below is
  // order-independent.
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile, tiles = tiles_x * tiles_y;
  auto for_each_tile = [&](const Splat& s, auto&& f) {
    for (int ty = s.y0 / kTile; ty <= s.y1 / kTile; ++ty) {
      for (int tx = s.x0 / kTile; tx <= s.x1 / kTile; ++tx) f(ty * tiles_x + tx);
    }
  };
  std::vector<size_t> tile_start(tiles + 1, 0);
  std::vector<float> radii;  // for the hole-filling reach
  radii.reserve(n);
  for (const Splat& s : projected) {
    if (s.r_px == 0.f) continue;
    radii.push_back(s.r_px);
    for_each_tile(s, [&](int t) { ++tile_start[t + 1]; });
  }
  for (int t = 0; t < tiles; ++t) tile_start[t + 1] += tile_start[t];
  std::vector<Splat> binned(tile_start[tiles]);
  {
    std::vector<size_t> fill(tile_start.begin(), tile_start.end() - 1);
    for (const Splat& s : projected) {
      if (s.r_px > 0.f) for_each_tile(s, [&](int t) { binned[fill[t]++] = s; });
    }
  }
  projected = std::vector<Splat>();

  FrameBuffers fb(W, H, normals != nullptr);
#pragma omp parallel for schedule(dynamic, 4)
  for (int t = 0; t < tiles; ++t) {
    const int tx = t % tiles_x, ty = t / tiles_x;
    const Rect tile{tx * kTile, std::min(W, (tx + 1) * kTile) - 1, ty * kTile, std::min(H, (ty + 1) * kTile) - 1};
    const Splat* list = binned.data() + tile_start[t];
    const size_t count = tile_start[t + 1] - tile_start[t];
    // 2. Visibility: nearest depth per pixel (a minimum, so the order of the splats is irrelevant).
    for (size_t k = 0; k < count; ++k) {
      for_each_pixel(list[k], tile, max_dz, [&](int x, int y, float, float z) {
        float& zb = fb.depth[static_cast<size_t>(y) * W + x];
        zb = std::min(zb, z);
      });
    }
    // 3. Blend the normals of the splats near the front depth (integer sums: order-independent).
    if (normals) {
      for (size_t k = 0; k < count; ++k) {
        const Splat& s = list[k];
        for_each_pixel(s, tile, max_dz, [&](int x, int y, float q, float z) {
          const size_t p = static_cast<size_t>(y) * W + x;
          if (z > fb.depth[p] + blend) return;
          const double w = 1.0 - q;
          int64_t* a = &fb.normal[3 * p];
          for (int c = 0; c < 3; ++c) a[c] += round_fixed(w * s.normal[c] * kFixed);
        });
      }
    }
  }

  // 4. Close the gaps between splats (random samples leave some at any radius that keeps detail). The
  // reach is twice the median splat radius: a median, unlike a sum, does not depend on the points' order.
  if (options.fill_holes && !radii.empty()) {
    std::nth_element(radii.begin(), radii.begin() + radii.size() / 2, radii.end());
    const int reach = std::min(kMaxHoleReach, 2 * ceil_int(radii[radii.size() / 2]));
    fill_holes(fb, reach, 2.f * std::max(radius, blend));
  }

  // 5. Shade.
  Shade sh;
  sh.shading = options.shading;
  sh.albedo = options.albedo;
  sh.ambient = options.ambient;
  const Vec3 l = normalized(options.light_dir);
  sh.light = normalized(add(add(scale(view.right, l[0]), scale(view.up, l[1])), scale(view.forward, -l[2])));
  Image image(W, H);
  const int64_t none[3] = {0, 0, 0};
#pragma omp parallel for schedule(static)
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const size_t p = static_cast<size_t>(y) * W + x;
      shade_pixel(sh, normals ? &fb.normal[3 * p] : none, fb.covered(p), options, image.pixel(x, y));
    }
  }
  return image;
}

Image render_points(const std::vector<float>& xyz, const std::vector<float>& normals, const Camera& camera,
                    const RenderOptions& options) {
  require(xyz.size() % 3 == 0, ErrorCode::kInvalidSize,
          "render_points: xyz has " + std::to_string(xyz.size()) + " floats, not a multiple of 3");
  require(normals.empty() || normals.size() == xyz.size(), ErrorCode::kInvalidSize,
          "render_points: " + std::to_string(normals.size()) + " normal floats for " + std::to_string(xyz.size()) +
              " xyz floats");
  return render_points(xyz.data(), normals.empty() ? nullptr : normals.data(), xyz.size() / 3, camera, options);
}

}  // namespace skirt::render
