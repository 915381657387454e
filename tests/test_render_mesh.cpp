// test_render_mesh.cpp: the triangle renderer (a mesh's silhouette, depth order and shading) and the
// point renderer's per-point splat radii (each point's kNN radius: exact values on a grid, and sparse
// regions drawn closed where one global radius leaves dots).
#include <gtest/gtest.h>

#include <cmath>

#include "base/error.hpp"
#include "body/mesh_marching_cubes.hpp"
#include "render/camera.hpp"
#include "render/local_spacing.hpp"
#include "render/mesh_renderer.hpp"
#include "render/point_renderer.hpp"
#include "test_support.hpp"

namespace skirt::render {
namespace {

// A closed sphere mesh of radius r at c from marching cubes.
body::TriMesh sphere_mesh(float r, float cx, float cy, float cz) {
  body::ScalarGrid g;
  g.nx = g.ny = g.nz = 33;
  g.h = 2.6f * r / 32;
  const float o[3] = {cx - 1.3f * r, cy - 1.3f * r, cz - 1.3f * r};
  for (int k = 0; k < 3; ++k) g.origin[k] = o[k];
  g.values.resize(33 * 33 * 33);
  for (int z = 0; z < 33; ++z)
    for (int y = 0; y < 33; ++y)
      for (int x = 0; x < 33; ++x)
        g.values[x + 33 * (y + 33 * z)] = std::hypot(o[0] + g.h * x - cx, o[1] + g.h * y - cy, o[2] + g.h * z - cz) - r;
  return body::marching_cubes(g);
}

int covered(const Image& img) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const unsigned char* p = &img.rgba[4 * (size_t(y) * img.width + x)];
      n += !(p[0] == 255 && p[1] == 255 && p[2] == 255);
    }
  return n;
}

TEST(RenderMesh, SilhouetteDepthAndNormals) {
  const body::TriMesh big = sphere_mesh(0.5f, 0.f, 0.f, 0.f), small = sphere_mesh(0.2f, 0.f, 0.f, 0.6f);
  Camera cam;
  cam.position = {0.f, 0.f, 3.f};
  cam.width = cam.height = 128;
  const Image img = render_mesh(big.v, big.f, {}, cam);
  // Silhouette of a sphere at distance 3: angular radius asin(0.5 / 3) on a 30-degree field of view.
  const double focal = 64.0 / std::tan(15.0 * M_PI / 180.0), rpx = focal * std::tan(std::asin(0.5 / 3.0));
  EXPECT_NEAR(covered(img), M_PI * rpx * rpx, 0.05 * M_PI * rpx * rpx);
  // Centre pixel faces the camera: normal (0, 0, 1) -> rgb (128, 128, 255).
  const unsigned char* c = &img.rgba[4 * (64 * 128 + 64)];
  EXPECT_NEAR(c[0], 128, 6);
  EXPECT_NEAR(c[1], 128, 6);
  EXPECT_GT(c[2], 250);
  // Depth order: a small sphere in front, merged into one mesh listed after or before, looks the same.
  body::TriMesh both = big, rev = small;
  const int nb = big.num_vertices(), ns = small.num_vertices();
  both.v.insert(both.v.end(), small.v.begin(), small.v.end());
  for (int i : small.f) both.f.push_back(i + nb);
  rev.v.insert(rev.v.end(), big.v.begin(), big.v.end());
  for (int i : big.f) rev.f.push_back(i + ns);
  RenderOptions lam;
  lam.shading = RenderOptions::kLambert;
  EXPECT_EQ(render_mesh(both.v, both.f, {}, cam, lam).rgba, render_mesh(rev.v, rev.f, {}, cam, lam).rgba);
  test::expect_error([&] { render_mesh(big.v, {0, 1, nb}, {}, cam); }, ErrorCode::kInvalidArgument, {"out of range"});
  test::expect_error([&] { render_mesh(big.v, big.f, {1.f}, cam); }, ErrorCode::kInvalidSize, {"normals"});
}

TEST(RenderLocalSpacing, GridValuesAndSparseRegions) {
  // A 20 x 20 grid of spacing 0.01: interior points' 4 nearest are at exactly 0.01.
  std::vector<float> grid;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) grid.insert(grid.end(), {0.01f * x, 0.01f * y, 0.f});
  const std::vector<float> s = local_point_spacing(grid.data(), 400);
  EXPECT_NEAR(s[5 * 20 + 7], 0.01f, 1e-6f);
  EXPECT_NEAR(s[0], 0.01f * (2.f + std::sqrt(2.f) + 2.f) / 4.f, 1e-6f);  // corner: h, h, h sqrt2, 2h
  // Dense patch (spacing 2 mm) plus a sparse region (spacing 4 cm): one global radius, set by the
  // dense majority, draws the sparse points as dots; local radii close them.
  std::vector<float> pts, nrm;
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 60; ++x) pts.insert(pts.end(), {-0.3f + 0.002f * x, 0.002f * y, 0.f});
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) pts.insert(pts.end(), {0.04f * x, 0.04f * y, 0.f});
  for (size_t i = 0; i < pts.size() / 3; ++i) nrm.insert(nrm.end(), {0.f, 0.f, 1.f});
  const Camera cam = frame_points(pts, 0.f, 128, 128);
  RenderOptions g, l;
  l.local_spacing = true;
  g.fill_holes = l.fill_holes = false;
  const Image a = render_points(pts, nrm, cam, g), b = render_points(pts, nrm, cam, l);
  auto right_half = [](const Image& img) {
    int n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = img.width / 2 + 8; x < img.width; ++x) n += img.rgba[4 * (size_t(y) * img.width + x)] != 255;
    return n;
  };
  EXPECT_GT(right_half(b), 3 * right_half(a));
  test::expect_error([&] { local_point_spacing(nullptr, 3); }, ErrorCode::kInvalidArgument, {"null"});
}

}  // namespace
}  // namespace skirt::render
