// test_render.cpp: the software point renderer against known scenes: pixel placement of single points,
// a sphere of points compared with the analytic sphere (normal colour and Lambert), occlusion and
// order/thread independence, camera framing and turntables, the spacing estimate against brute force,
// image layout helpers, PNG round trips and argument errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "base/error.hpp"
#include "geometry/nn_reference.hpp"
#include "io/png.hpp"
#include "render/camera.hpp"
#include "render/image.hpp"
#include "render/point_renderer.hpp"
#include "render/point_spacing.hpp"
#include "render/turntable.hpp"
#include "test_support.hpp"

namespace {

using namespace skirt::render;
using skirt::ErrorCode;

constexpr float kPi = 3.14159265358979f;

// n points evenly spread on a sphere (Fibonacci lattice); the unit normals go to `normals`.
std::vector<float> fibonacci_sphere(int n, float radius, std::vector<float>* normals) {
  std::vector<float> xyz(3 * n);
  normals->resize(3 * n);
  const float golden = kPi * (3.f - std::sqrt(5.f));
  for (int i = 0; i < n; ++i) {
    const float y = 1.f - 2.f * (i + 0.5f) / n, r = std::sqrt(1.f - y * y), a = golden * i;
    const float nv[3] = {r * std::cos(a), y, r * std::sin(a)};
    for (int k = 0; k < 3; ++k) {
      (*normals)[3 * i + k] = nv[k];
      xyz[3 * i + k] = radius * nv[k];
    }
  }
  return xyz;
}

Camera look_from_z(float distance, int size, float fov = 30.f) {
  Camera c;
  c.position = {0.f, 0.f, distance};
  c.width = c.height = size;
  c.fov_y_degrees = fov;
  return c;
}

int max_channel_diff(const unsigned char* a, const std::array<int, 3>& b) {
  int d = 0;
  for (int k = 0; k < 3; ++k) d = std::max(d, std::abs(int(a[k]) - b[k]));
  return d;
}

int to_byte(float c) { return static_cast<int>(std::lround(std::clamp(c, 0.f, 1.f) * 255.f)); }

// Where the ray through pixel (x, y) meets the unit sphere at the origin: its normal, and the ray's
// closest approach to the centre (< 1 means a hit).
struct SphereHit {
  Vec3 normal;
  float approach;
};
SphereHit hit_unit_sphere(const ViewTransform& v, int x, int y) {
  const Vec3 d = normalized(
      add(add(scale(v.forward, v.focal_px), scale(v.right, x + 0.5f - v.cx)), scale(v.up, -(y + 0.5f - v.cy))));
  const float b = dot(v.origin, d), c = dot(v.origin, v.origin) - 1.f;
  SphereHit h{{0.f, 0.f, 0.f}, std::sqrt(std::max(0.f, dot(v.origin, v.origin) - b * b))};
  if (b * b - c > 0.f) h.normal = normalized(add(v.origin, scale(d, -b - std::sqrt(b * b - c))));
  return h;
}

struct Stats {
  int max_diff = 0;
  double mean_diff = 0;
  int hits = 0, bad_background = 0;
};

// Compares a render of the unit sphere with the analytic sphere: pixels whose ray passes within 0.9
// of the centre against expected(normal); pixels missing it by 10% against the background.
template <typename Expected>
Stats compare_with_sphere(const Image& im, const Camera& cam, Expected expected) {
  const ViewTransform v = ViewTransform::from(cam);
  Stats s;
  double sum = 0;
  for (int y = 0; y < im.height; ++y) {
    for (int x = 0; x < im.width; ++x) {
      const SphereHit h = hit_unit_sphere(v, x, y);
      const unsigned char* p = im.pixel(x, y);
      if (h.approach < 0.9f) {
        const int d = max_channel_diff(p, expected(h.normal));
        s.max_diff = std::max(s.max_diff, d);
        sum += d;
        ++s.hits;
      } else if (h.approach > 1.1f) {
        s.bad_background += max_channel_diff(p, {255, 255, 255}) != 0;
      }
    }
  }
  s.mean_diff = sum / std::max(1, s.hits);
  return s;
}

// ---------------------------------------------------------------------------------------------------
// Pixel placement

TEST(RenderPoints, SinglePointAtCentreLandsOnCentrePixelOnly) {
  const float p[3] = {0.f, 0.f, 0.f}, n[3] = {0.f, 0.f, 1.f};
  const Image im = render_points(p, n, 1, look_from_z(5.f, 65));
  ASSERT_EQ(im.width, 65);
  ASSERT_EQ(im.rgba.size(), 65u * 65u * 4u);
  for (int y = 0; y < 65; ++y) {
    for (int x = 0; x < 65; ++x) {
      const unsigned char* px = im.pixel(x, y);
      if (x == 32 && y == 32) {
        // Facing the camera: (0.5, 0.5, 1) * 255, as io::normal_colors rounds it.
        EXPECT_EQ(max_channel_diff(px, {128, 128, 255}), 0);
      } else {
        ASSERT_EQ(max_channel_diff(px, {255, 255, 255}), 0) << x << "," << y;
      }
      EXPECT_EQ(px[3], 255);
    }
  }
}

TEST(RenderPoints, OffCentrePointLandsWhereThePinholeModelSays) {
  const Camera cam = look_from_z(5.f, 65);
  const float focal = 32.5f / std::tan(15.f * kPi / 180.f);
  // Centre of pixel column 40 (x right) and row 20 (y up means a smaller row).
  const float p[3] = {(40.5f - 32.5f) * 5.f / focal, (32.5f - 20.5f) * 5.f / focal, 0.f};
  RenderOptions o;
  o.shading = RenderOptions::kLambert;
  o.albedo = {0.f, 0.f, 1.f};
  const Image im = render_points(p, nullptr, 1, cam, o);
  int covered = 0;
  for (int y = 0; y < 65; ++y) {
    for (int x = 0; x < 65; ++x) covered += im.pixel(x, y)[0] != 255;
  }
  EXPECT_EQ(covered, 1);
  EXPECT_EQ(max_channel_diff(im.pixel(40, 20), {0, 0, 255}), 0);  // no normals: flat albedo
}

TEST(RenderPoints, SplatRadiusFollowsSpacingAndDepth) {
  // One point with a given spacing: radius = spacing * radius_scale, in pixels focal * r / depth.
  const Camera cam = look_from_z(4.f, 101);
  const float focal = 50.5f / std::tan(15.f * kPi / 180.f);
  const float p[3] = {0.f, 0.f, 0.f};
  RenderOptions o;
  o.point_spacing = 0.05f;
  o.radius_scale = 2.f;
  const Image im = render_points(p, nullptr, 1, cam, o);
  const float r_px = focal * 0.1f / 4.f;
  int covered = 0, expected = 0;
  for (int y = 0; y < 101; ++y) {
    for (int x = 0; x < 101; ++x) {
      const float dx = x + 0.5f - 50.5f, dy = y + 0.5f - 50.5f;
      expected += dx * dx + dy * dy < r_px * r_px;
      covered += im.pixel(x, y)[0] != 255;
    }
  }
  EXPECT_GT(r_px, 4.f);
  EXPECT_EQ(covered, expected);
}

// ---------------------------------------------------------------------------------------------------
// The sphere against the analytic sphere

TEST(RenderPoints, SphereNormalColourMatchesAnalyticNormals) {
  std::vector<float> nrm;
  const std::vector<float> xyz = fibonacci_sphere(20000, 1.f, &nrm);
  const Camera cam = frame_points(xyz, 0.f, 129, 129);
  const Image im = render_points(xyz.data(), nrm.data(), 20000, cam);
  EXPECT_LE(max_channel_diff(im.pixel(64, 64), {128, 128, 255}), 2);
  for (int c : {0, 128}) {
    for (int r : {0, 128}) EXPECT_EQ(max_channel_diff(im.pixel(c, r), {255, 255, 255}), 0);
  }
  const Stats s = compare_with_sphere(im, cam, [](const Vec3& n) {
    return std::array<int, 3>{to_byte(n[0] * 0.5f + 0.5f), to_byte(n[1] * 0.5f + 0.5f), to_byte(n[2] * 0.5f + 0.5f)};
  });
  EXPECT_GT(s.hits, 5000);
  // Blending the normals of the splats around a pixel recovers the surface normal to about a degree
  // (measured: max 1, mean 0.3 levels).
  EXPECT_LE(s.max_diff, 3);
  EXPECT_LE(s.mean_diff, 1.0);
  EXPECT_EQ(s.bad_background, 0);
}

TEST(RenderPoints, LambertDarkensTowardsTheSilhouette) {
  std::vector<float> nrm;
  const std::vector<float> xyz = fibonacci_sphere(20000, 1.f, &nrm);
  const Camera cam = frame_points(xyz, 0.f, 129, 129);
  RenderOptions o;
  o.shading = RenderOptions::kLambert;
  o.albedo = {1.f, 0.5f, 0.25f};
  o.ambient = 0.2f;
  const Image im = render_points(xyz.data(), nrm.data(), 20000, cam, o);
  const ViewTransform v = ViewTransform::from(cam);
  const Vec3 headlight = scale(v.forward, -1.f);
  const Stats s = compare_with_sphere(im, cam, [&](const Vec3& n) {
    const float k = 0.2f + 0.8f * std::abs(dot(n, headlight));
    return std::array<int, 3>{to_byte(k), to_byte(0.5f * k), to_byte(0.25f * k)};
  });
  EXPECT_LE(s.max_diff, 3);
  EXPECT_LE(s.mean_diff, 1.0);
  EXPECT_EQ(s.bad_background, 0);
  // Along the centre row to the right: brightest at the centre, never brighter further out, and dark
  // near the limb as the analytic sphere is (perspective makes the limb face the lens partly).
  EXPECT_GE(im.pixel(64, 64)[0], 253);
  int last = 255, x = 64;
  for (; hit_unit_sphere(v, x + 1, 64).approach < 0.95f; ++x) {
    EXPECT_LE(im.pixel(x, 64)[0], last + 1) << x;
    last = std::min(last, int(im.pixel(x, 64)[0]));
  }
  const int limb = to_byte(0.2f + 0.8f * std::abs(dot(hit_unit_sphere(v, x, 64).normal, headlight)));
  EXPECT_LT(limb, 0.7 * 255);
  EXPECT_NEAR(im.pixel(x, 64)[0], limb, 8);  // measured 3
}

TEST(RenderPoints, WithoutNormalsCoveredPixelsTakeTheAlbedo) {
  std::vector<float> nrm;
  const std::vector<float> xyz = fibonacci_sphere(5000, 1.f, &nrm);
  const Camera cam = frame_points(xyz, 0.f, 64, 64);
  RenderOptions o;
  o.albedo = {0.2f, 0.4f, 0.6f};
  o.background = {0.f, 0.f, 0.f};
  const Image im = render_points(xyz.data(), nullptr, 5000, cam, o);
  int covered = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const unsigned char* p = im.pixel(x, y);
      if (p[0] == 0 && p[1] == 0 && p[2] == 0) continue;
      ++covered;
      ASSERT_EQ(max_channel_diff(p, {51, 102, 153}), 0);
    }
  }
  EXPECT_GT(covered, 1000);
  EXPECT_EQ(im.pixel(32, 32)[2], 153);
}

// A front plane facing the camera (z = 0, normal +z) without the points in |x|, |y| < hole at its
// centre, in front of a larger back plane (z = -1, normal +y so it shows green), both at pitch 0.02.
std::vector<float> two_planes(float hole, std::vector<float>* normals) {
  std::vector<float> xyz;
  normals->clear();
  for (int i = -30; i < 30; ++i) {
    for (int j = -30; j < 30; ++j) {
      const float x = 0.02f * i + 0.01f, y = 0.02f * j + 0.01f;
      if (std::abs(x) < hole && std::abs(y) < hole) continue;
      xyz.insert(xyz.end(), {x, y, 0.f});
      normals->insert(normals->end(), {0.f, 0.f, 1.f});
    }
  }
  for (int i = -50; i < 50; ++i) {
    for (int j = -50; j < 50; ++j) {
      xyz.insert(xyz.end(), {0.02f * i + 0.01f, 0.02f * j + 0.01f, -1.f});
      normals->insert(normals->end(), {0.f, 1.f, 0.f});
    }
  }
  return xyz;
}

TEST(RenderPoints, HoleFillingClosesSmallGapsOnly) {
  const Camera cam = look_from_z(5.f, 101);  // 37.7 px per unit at z = 0
  RenderOptions on, off;
  on.point_spacing = off.point_spacing = 0.02f;  // pitch 0.75 px, splat radius 1.5 px, reach 4 px
  off.fill_holes = false;
  const std::array<int, 3> front{128, 128, 255}, back{128, 255, 128};
  std::vector<float> nrm;
  for (float hole : {0.06f, 0.22f}) {
    const std::vector<float> xyz = two_planes(hole, &nrm);
    const size_t n = xyz.size() / 3;
    const Image filled = render_points(xyz.data(), nrm.data(), n, cam, on);
    const Image open = render_points(xyz.data(), nrm.data(), n, cam, off);
    EXPECT_EQ(max_channel_diff(open.pixel(50, 50), back), 0) << hole;  // the back plane shows through
    // The gap left between the splats is 2.3 px across for the small hole (closed) and 14 px for the
    // large one, more than twice the reach (stays open).
    EXPECT_EQ(max_channel_diff(filled.pixel(50, 50), hole < 0.1f ? front : back), 0) << hole;
    // Only pixels inside the hole change: the front plane's outline and the back plane stay.
    const int half = static_cast<int>(std::ceil(37.7f * hole));
    for (int y = 0; y < 101; ++y) {
      for (int x = 0; x < 101; ++x) {
        if (std::abs(x + 0.5f - 50.5f) <= half && std::abs(y + 0.5f - 50.5f) <= half) continue;
        const unsigned char* o = open.pixel(x, y);
        ASSERT_EQ(max_channel_diff(filled.pixel(x, y), {o[0], o[1], o[2]}), 0) << hole << ": " << x << "," << y;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------------
// Occlusion, order and thread independence

TEST(RenderPoints, NearerPointWinsInEitherOrder) {
  // Far point facing +x (reddish), near point facing +y (greenish), on the same ray.
  const std::vector<float> xyz_a{0.f, 0.f, 0.f, 0.f, 0.f, 1.f}, nrm_a{1.f, 0.f, 0.f, 0.f, 1.f, 0.f};
  const std::vector<float> xyz_b{0.f, 0.f, 1.f, 0.f, 0.f, 0.f}, nrm_b{0.f, 1.f, 0.f, 1.f, 0.f, 0.f};
  RenderOptions o;
  o.point_spacing = 0.05f;  // splats of a few pixels, depth gap 1 >> blend window
  const Camera cam = look_from_z(5.f, 33);
  const Image a = render_points(xyz_a.data(), nrm_a.data(), 2, cam, o);
  const Image b = render_points(xyz_b.data(), nrm_b.data(), 2, cam, o);
  EXPECT_EQ(max_channel_diff(a.pixel(16, 16), {128, 255, 128}), 0);
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(RenderPoints, PermutedPointsAndThreadCountsGiveIdenticalImages) {
  std::vector<float> nrm;
  const std::vector<float> xyz = fibonacci_sphere(20000, 1.f, &nrm);
  std::vector<int> perm(20000);
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(7));
  std::vector<float> pxyz(xyz.size()), pnrm(nrm.size());
  for (int i = 0; i < 20000; ++i) {
    for (int k = 0; k < 3; ++k) {
      pxyz[3 * i + k] = xyz[3 * perm[i] + k];
      pnrm[3 * i + k] = nrm[3 * perm[i] + k];
    }
  }
  const Camera cam = frame_points(xyz, 30.f, 96, 96);
  for (auto shading : {RenderOptions::kNormalColor, RenderOptions::kLambert}) {
    RenderOptions o;
    o.shading = shading;
    const Image ref = render_points(xyz.data(), nrm.data(), 20000, cam, o);
    EXPECT_EQ(render_points(xyz.data(), nrm.data(), 20000, cam, o).rgba, ref.rgba) << "repeat";
    EXPECT_EQ(render_points(pxyz.data(), pnrm.data(), 20000, cam, o).rgba, ref.rgba) << "permuted";
#ifdef _OPENMP
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const Image one = render_points(xyz.data(), nrm.data(), 20000, cam, o);
    omp_set_num_threads(std::max(3, threads));
    const Image many = render_points(pxyz.data(), pnrm.data(), 20000, cam, o);
    omp_set_num_threads(threads);
    EXPECT_EQ(one.rgba, ref.rgba) << "1 thread";
    EXPECT_EQ(many.rgba, ref.rgba) << "several threads";
#endif
  }
}

TEST(RenderPoints, SkipsNonFiniteAndBehindCameraPoints) {
  const float nan = std::nanf("");
  const std::vector<float> xyz{0.f, 0.f, 0.f, nan, 0.f, 0.f, 0.f, 0.f, 9.f, 0.f, 0.f, 5.f};
  const std::vector<float> nrm{0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f, 0.f};
  const Camera cam = look_from_z(5.f, 33);
  RenderOptions o;
  o.point_spacing = 0.05f;
  const Image all = render_points(xyz.data(), nrm.data(), 4, cam, o);
  const Image one = render_points(xyz.data(), nrm.data(), 1, cam, o);
  EXPECT_EQ(all.rgba, one.rgba);
}

// ---------------------------------------------------------------------------------------------------
// Camera framing and turntables

TEST(Camera, FramingKeepsEveryPointInsideTheMargin) {
  std::vector<float> xyz = skirt::test::random_floats(3 * 3000, 11);
  for (size_t i = 0; i < xyz.size(); i += 3) {  // an off-centre box, much taller than deep
    xyz[i] = 1.f + 0.8f * xyz[i];
    xyz[i + 1] = 2.f * xyz[i + 1] - 3.f;
    xyz[i + 2] = 0.3f * xyz[i + 2] + 5.f;
  }
  const FramingOptions f{0.1f, 40.f};
  for (const auto& size : {std::array<int, 2>{64, 64}, {200, 100}, {100, 200}}) {
    for (float yaw : {0.f, 37.f, 90.f, 180.f, 271.f}) {
      const Camera cam = frame_points(xyz, yaw, size[0], size[1], f);
      EXPECT_FLOAT_EQ(cam.fov_y_degrees, 40.f);
      const ViewTransform v = ViewTransform::from(cam);
      float lo_x = 1e9f, hi_x = -1e9f, lo_y = 1e9f, hi_y = -1e9f;
      for (size_t i = 0; i < xyz.size(); i += 3) {
        const Vec3 c = v.to_camera(&xyz[i]);
        ASSERT_GT(c[2], 0.f);
        float sx, sy;
        v.to_pixel(c, &sx, &sy);
        lo_x = std::min(lo_x, sx), hi_x = std::max(hi_x, sx), lo_y = std::min(lo_y, sy), hi_y = std::max(hi_y, sy);
      }
      const float w = size[0], h = size[1], eps = 1e-3f * std::max(w, h);
      EXPECT_GE(lo_x, 0.1f * w - eps) << yaw;
      EXPECT_LE(hi_x, 0.9f * w + eps) << yaw;
      EXPECT_GE(lo_y, 0.1f * h - eps) << yaw;
      EXPECT_LE(hi_y, 0.9f * h + eps) << yaw;
      // Tight: the points reach to within a few pixels of the margin on at least one side.
      const float slack = std::min({lo_x - 0.1f * w, 0.9f * w - hi_x, lo_y - 0.1f * h, 0.9f * h - hi_y});
      EXPECT_LT(slack, 0.05f * std::max(w, h)) << yaw;
    }
  }
}

TEST(Camera, FrontViewLooksDownMinusZWithYUp) {
  const std::vector<float> xyz{-1.f, 0.f, 0.f, 1.f, 2.f, 0.f};
  const Camera cam = frame_points(xyz, 0.f, 64, 64);
  EXPECT_FLOAT_EQ(cam.target[0], 0.f);
  EXPECT_FLOAT_EQ(cam.target[1], 1.f);
  EXPECT_GT(cam.position[2], 1.f);
  EXPECT_FLOAT_EQ(cam.position[0], 0.f);
  const ViewTransform v = ViewTransform::from(cam);
  float sx, sy;
  v.to_pixel(v.to_camera(&xyz[3]), &sx, &sy);  // (1, 2, 0): right and up of the centre
  EXPECT_GT(sx, 32.f);
  EXPECT_LT(sy, 32.f);
  const Camera side = frame_points(xyz, 90.f, 64, 64);
  EXPECT_GT(side.position[0], 1.f);
  EXPECT_NEAR(side.position[2], 0.f, 1e-5f);
}

TEST(Camera, TurntableSharesOneDistanceAndRendersEachFrame) {
  std::vector<float> nrm;
  std::vector<float> xyz = fibonacci_sphere(4000, 1.f, &nrm);
  for (size_t i = 0; i < xyz.size(); i += 3) xyz[i] *= 2.f;  // an ellipsoid: framing depends on yaw
  const std::vector<Camera> cams = turntable_cameras(xyz.data(), 4000, 6, 48, 64, 10.f);
  ASSERT_EQ(cams.size(), 6u);
  const float d0 = norm(sub(cams[0].position, cams[0].target));
  float widest = 0.f;
  for (int k = 0; k < 6; ++k) {
    EXPECT_NEAR(norm(sub(cams[k].position, cams[k].target)), d0, 1e-4f * d0);
    const Camera single = frame_points(xyz, 10.f + 60.f * k, 48, 64);
    widest = std::max(widest, norm(sub(single.position, single.target)));
  }
  EXPECT_NEAR(d0, widest, 1e-4f * d0);
  RenderOptions o;
  o.shading = RenderOptions::kLambert;
  const std::vector<Image> frames = render_turntable(xyz.data(), nrm.data(), 4000, 6, 48, 64, o, 10.f);
  ASSERT_EQ(frames.size(), 6u);
  o.point_spacing = estimate_point_spacing(xyz.data(), 4000);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(frames[k].width, 48);
    EXPECT_EQ(frames[k].rgba, render_points(xyz.data(), nrm.data(), 4000, cams[k], o).rgba) << k;
  }
  EXPECT_NE(frames[0].rgba, frames[1].rgba);
}

// ---------------------------------------------------------------------------------------------------
// Point spacing

TEST(PointSpacing, RegularGridGivesItsPitch) {
  std::vector<float> xyz;
  for (int i = 0; i < 120; ++i) {
    for (int j = 0; j < 100; ++j) xyz.insert(xyz.end(), {0.01f * i, 0.5f, 0.01f * j});
  }
  EXPECT_NEAR(estimate_point_spacing(xyz.data(), 12000), 0.01f, 1e-4f);
  // Exact duplicates are not neighbours; a few far outliers barely move the robust mean.
  std::vector<float> more = xyz;
  more.insert(more.end(), xyz.begin(), xyz.begin() + 3 * 3000);
  for (int k = 0; k < 60; ++k) more.insert(more.end(), {50.f + k, -20.f, 3.f * k});
  EXPECT_NEAR(estimate_point_spacing(more.data(), more.size() / 3), 0.01f, 2e-4f);
}

TEST(PointSpacing, MatchesBruteForceAndIgnoresOrder) {
  std::vector<float> nrm;
  std::vector<float> xyz = fibonacci_sphere(30000, 0.7f, &nrm);
  // Jitter so the distances vary, then compute the same trimmed mean over all points exactly.
  const std::vector<float> jitter = skirt::test::random_floats(xyz.size(), 3, -0.002f, 0.002f);
  for (size_t i = 0; i < xyz.size(); ++i) xyz[i] += jitter[i];
  skirt::geometry::FlannIndex index(xyz);
  std::vector<int> kidx;
  std::vector<float> kd2;
  index.knn(xyz, 2, kidx, kd2, 2);
  std::vector<float> d(30000);
  for (int i = 0; i < 30000; ++i) d[i] = std::sqrt(kd2[2 * i + 1]);
  std::sort(d.begin(), d.end());
  const double exact = std::accumulate(d.begin() + 3000, d.end() - 3000, 0.0) / 24000;
  const float est = estimate_point_spacing(xyz.data(), 30000);
  EXPECT_NEAR(est, exact, 0.01 * exact);  // measured 0.05%
  std::vector<float> rev(xyz.size());
  for (int i = 0; i < 30000; ++i) std::copy_n(&xyz[3 * (29999 - i)], 3, &rev[3 * i]);
  EXPECT_EQ(estimate_point_spacing(rev.data(), 30000), est);
}

TEST(PointSpacing, DegenerateSets) {
  const float one[3] = {1.f, 2.f, 3.f};
  EXPECT_EQ(estimate_point_spacing(one, 1), 0.f);
  EXPECT_EQ(estimate_point_spacing(nullptr, 0), 0.f);
  const std::vector<float> same{1.f, 2.f, 3.f, 1.f, 2.f, 3.f};
  EXPECT_EQ(estimate_point_spacing(same.data(), 2), 0.f);
  const std::vector<float> two{0.f, 0.f, 0.f, 0.f, 3.f, 4.f};
  EXPECT_FLOAT_EQ(estimate_point_spacing(two.data(), 2), 5.f);
}

// ---------------------------------------------------------------------------------------------------
// Layout and PNG

TEST(Image, GridAndSideBySidePlaceImagesInCells) {
  const Image red(3, 2, {255, 0, 0, 255}), blue(2, 4, {0, 0, 255, 255});
  const Image row = side_by_side({red, blue}, 1, {0, 255, 0, 255});
  ASSERT_EQ(row.width, 3 + 1 + 3);
  ASSERT_EQ(row.height, 4);
  EXPECT_EQ(row.pixel(0, 1)[0], 255);  // red centred vertically in a 3x4 cell: rows 1-2
  EXPECT_EQ(row.pixel(0, 0)[1], 255);  // fill above it
  EXPECT_EQ(row.pixel(3, 2)[1], 255);  // the gap column
  EXPECT_EQ(row.pixel(4, 0)[1], 0);    // blue in its 3-wide cell at offset (3 - 2) / 2 = 0: columns 4-5
  EXPECT_EQ(row.pixel(5, 0)[2], 255);
  EXPECT_EQ(row.pixel(6, 3)[1], 255);
  const Image g = grid({red, blue, red}, 2, 2);
  EXPECT_EQ(g.width, 3 + 2 + 3);
  EXPECT_EQ(g.height, 4 + 2 + 4);
  EXPECT_EQ(g.pixel(0, 7)[0], 255);  // third image: second row, rows 6 + 1 .. 6 + 2
  EXPECT_EQ(g.pixel(0, 7)[1], 0);
  EXPECT_EQ(g.pixel(7, 7)[1], 255);  // empty fourth cell: fill
  Image broken = red;
  broken.rgba.pop_back();
  EXPECT_THROW(side_by_side({red, broken}, 0), skirt::Error);
  EXPECT_THROW(grid({}, 1, 0), skirt::Error);
  EXPECT_THROW(grid({red}, 0, 0), skirt::Error);
}

TEST(Image, PngRoundTripIsExact) {
  std::vector<float> nrm;
  const std::vector<float> xyz = fibonacci_sphere(3000, 1.f, &nrm);
  const Image im = render_points(xyz.data(), nrm.data(), 3000, frame_points(xyz, 20.f, 40, 30));
  const std::string path = skirt::test::temp_dir() + "/sphere.png";
  save_png(path, im);
  const skirt::io::PngImage back = skirt::io::read_png(path);
  EXPECT_EQ(back.width, 40);
  EXPECT_EQ(back.height, 30);
  ASSERT_EQ(back.channels, 4);
  EXPECT_EQ(back.pixels, im.rgba);
  EXPECT_THROW(save_png(path, Image()), skirt::Error);
}

// ---------------------------------------------------------------------------------------------------
// Errors

template <typename F>
void expect_invalid(F&& f, const char* needle) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning " << needle;
  } catch (const skirt::Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(RenderErrors, BadArgumentsNameTheProblem) {
  const float p[3] = {0.f, 0.f, 0.f};
  const Camera cam = look_from_z(5.f, 16);
  RenderOptions o;
  o.width = 32;
  o.height = 32;
  expect_invalid([&] { render_points(p, nullptr, 1, cam, o); }, "differs from the camera");
  o = {};
  o.radius_scale = 0.f;
  expect_invalid([&] { render_points(p, nullptr, 1, cam, o); }, "radius_scale");
  o = {};
  o.light_dir = {0.f, 0.f, 0.f};
  expect_invalid([&] { render_points(p, nullptr, 1, cam, o); }, "light_dir");
  expect_invalid([&] { render_points(nullptr, nullptr, 1, cam); }, "xyz is null");
  try {
    render_points(std::vector<float>{0.f, 0.f, 0.f}, std::vector<float>{0.f, 0.f}, cam);
    ADD_FAILURE() << "normals of the wrong size accepted";
  } catch (const skirt::Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidSize) << e.what();
  }
  EXPECT_EQ(render_points(std::vector<float>{0.f, 0.f, 0.f}, {}, cam).rgba, render_points(p, nullptr, 1, cam).rgba);
  Camera bad = cam;
  bad.up = {0.f, 0.f, 1.f};
  expect_invalid([&] { render_points(p, nullptr, 1, bad); }, "parallel");
  bad = cam;
  bad.target = bad.position;
  expect_invalid([&] { render_points(p, nullptr, 1, bad); }, "coincide");
  bad = cam;
  bad.fov_y_degrees = 180.f;
  expect_invalid([&] { render_points(p, nullptr, 1, bad); }, "fov_y_degrees");
  const float nan3[3] = {std::nanf(""), 0.f, 0.f};
  expect_invalid([&] { frame_points(nan3, 1, 0.f, 16, 16); }, "no finite point");
  expect_invalid([&] { frame_points(p, 1, 0.f, 0, 16); }, "image size");
  expect_invalid([&] { frame_points(p, 1, 0.f, 100000, 100000); }, "image size");
  expect_invalid([&] { frame_points(p, 1, 0.f, 16, 16, {0.5f, 30.f}); }, "margin");
  expect_invalid([&] { turntable_cameras(p, 1, 0, 16, 16); }, "frames");
}

}  // namespace
