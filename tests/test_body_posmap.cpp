// test_body_posmap.cpp: UV rasterisation, posmaps, the query set and barycentric interpolation
// (lib/body/posmap.hpp) on the synthetic chain body: device == CPU, posmap pixels on the posed surface,
// SkiRT's UV flip/snapping, interpolated weights.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "body/posmap.hpp"
#include "body/procedural_body.hpp"
#include "runtime/runtime.hpp"
#include "test_body_chain.hpp"
#include "test_support.hpp"

namespace skirt::body {
namespace {

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection §5.1.5).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

PoseBatch some_poses(const BodyModel& m, int frames) {
  PoseBatch b;
  b.frames = frames;
  b.poses = test::random_floats(static_cast<size_t>(frames) * m.num_joints * 3, 3, -0.7f, 0.7f);
  b.trans = test::random_floats(static_cast<size_t>(frames) * 3, 4, -0.3f, 0.3f);
  b.betas = {0.5f, -0.3f};
  return b;
}

class BodyPosmap : public ::testing::TestWithParam<int> {};

TEST_P(BodyPosmap, DeviceRasterMatchesCpuAndCoversTheAtlas) {
  const int R = GetParam();
  const BodyModel m = test::make_chain_body();
  const UvRaster cpu = rasterize_uv_cpu(m, R);
  const UvRaster dev = rasterize_uv_device(test::runtime(), m, R);
  ASSERT_EQ(cpu.face, dev.face);
  for (size_t i = 0; i < cpu.bary.size(); ++i) ASSERT_NEAR(cpu.bary[i], dev.bary[i], 1e-6) << i;
  // Covered pixel count ≈ atlas area · R² (24 cells of (1/6−0.02)×(1/4−0.02)), within the cells' perimeters.
  const double area = 24 * (1 / 6.0 - 0.02) * (0.25 - 0.02) * R * R;
  const double perimeter = 24 * 2 * ((1 / 6.0 - 0.02) + (0.25 - 0.02)) * R;
  EXPECT_NEAR(cpu.covered(), area, perimeter);
  // Barycentrics are convex and reproduce the pixel centre from the atlas UVs (to the 1/256-pixel grid).
  for (int p = 0; p < R * R; ++p) {
    const int f = cpu.face[p];
    if (f < 0) continue;
    float s = 0, u = 0, v = 0;
    for (int k = 0; k < 3; ++k) {
      const float b = cpu.bary[p * 3 + k];
      ASSERT_GE(b, 0.f);
      s += b;
      u += b * m.uvs[m.uv_faces[f * 3 + k] * 2];
      v += b * m.uvs[m.uv_faces[f * 3 + k] * 2 + 1];
    }
    ASSERT_NEAR(s, 1.f, 1e-6);
    EXPECT_NEAR(u, (p % R + 0.5f) / R, 1.0f / (R * 256));
    EXPECT_NEAR(1.f - v, (p / R + 0.5f) / R, 1.0f / (R * 256));  // the v flip: row 0 at v = 1
  }
}

TEST_P(BodyPosmap, EveryValidPixelLiesOnThePosedSurface) {
  const int R = GetParam();
  const BodyModel m = test::make_chain_body();
  const UvRaster raster = rasterize_uv_cpu(m, R);
  const PosedMeshes posed = pose_cpu(m, some_poses(m, 1));
  const std::vector<float> pm = posmap_cpu(m, raster, posed.vertices.data());
  ASSERT_EQ(pm.size(), static_cast<size_t>(R) * R * 3);
  const auto vert = [&](int i) {
    return Eigen::Vector3d(posed.vertices[i * 3], posed.vertices[i * 3 + 1], posed.vertices[i * 3 + 2]);
  };
  double worst = 0;
  for (int p = 0; p < R * R; ++p) {
    const Eigen::Vector3d x(pm[p * 3], pm[p * 3 + 1], pm[p * 3 + 2]);
    if (raster.face[p] < 0) {
      ASSERT_EQ(x.squaredNorm(), 0.0) << "background pixel " << p << " is not 0";
      continue;
    }
    double best = 1e30;
    for (int f = 0; f < m.num_faces() && best > 1e-5; ++f)
      best = std::min(
          best, point_triangle_distance(x, vert(m.faces[f * 3]), vert(m.faces[f * 3 + 1]), vert(m.faces[f * 3 + 2])));
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, 1e-4);
}

TEST_P(BodyPosmap, DevicePosmapMatchesCpuForABatch) {
  const int R = GetParam();
  Runtime& rt = test::runtime();
  const BodyModel m = test::make_chain_body();
  const UvRaster raster = rasterize_uv_device(rt, m, R);
  BodyPoser poser(rt, m);
  const PoseBatch b = some_poses(m, 3);
  Buffer verts, normals, maps;
  poser.pose(b, verts, normals);
  BaryInterpolator interp = BaryInterpolator::for_posmap(rt, m, raster);
  interp.interpolate(verts, 3, b.frames, static_cast<size_t>(m.num_vertices) * 3, maps);
  std::vector<float> got(static_cast<size_t>(b.frames) * R * R * 3);
  maps.read(rt, got.data(), got.size() * sizeof(float));
  const PosedMeshes ref = pose_cpu(m, b);
  for (int f = 0; f < b.frames; ++f) {
    const std::vector<float> pm = posmap_cpu(m, raster, &ref.vertices[static_cast<size_t>(f) * m.num_vertices * 3]);
    for (size_t i = 0; i < pm.size(); ++i) ASSERT_NEAR(got[f * pm.size() + i], pm[i], 2e-6) << "frame " << f;
  }
}

TEST_P(BodyPosmap, QuerySetUsesSkirtFlipAndSnapping) {
  const int R = GetParam();
  const BodyModel m = test::make_chain_body();
  const UvRaster raster = rasterize_uv_cpu(m, R);
  const QuerySet q = make_query_set(raster);
  ASSERT_EQ(q.size(), raster.covered());
  for (int i = 0; i < q.size(); ++i) {
    const int p = q.pixel[i], r = p / R, c = p % R;
    if (i > 0) ASSERT_GT(p, q.pixel[i - 1]);  // row-major order
    ASSERT_EQ(q.face[i], raster.face[p]);
    // The reference formula on the float bary·vt (with its rounding noise), v flipped.
    float u = 0, v = 0;
    for (int k = 0; k < 3; ++k) {
      u += q.bary[i * 3 + k] * m.uvs[m.uv_faces[q.face[i] * 3 + k] * 2];
      v += q.bary[i * 3 + k] * m.uvs[m.uv_faces[q.face[i] * 3 + k] * 2 + 1];
    }
    if (R == 256) {
      // Snapping lands exactly on the pixel's align_corners=True coordinate c/255, row r/255.
      EXPECT_EQ(q.uv[i * 2], c / 255.f);
      EXPECT_EQ(q.uv[i * 2 + 1], r / 255.f);
      EXPECT_EQ(snap_query_uv(u), q.uv[i * 2]);
      EXPECT_EQ(snap_query_uv(1.f - v), q.uv[i * 2 + 1]);
    } else {
      // At 128 the reference's 256-grid formula gives the even neighbour 2c/255 of the tie.
      EXPECT_EQ(q.uv[i * 2], (2 * c) / 255.f);
      EXPECT_EQ(q.uv[i * 2 + 1], (2 * r) / 255.f);
      EXPECT_NEAR(snap_query_uv(u), q.uv[i * 2], 1.01f / 255.f);
    }
    for (int k = 0; k < 2; ++k) {
      EXPECT_FLOAT_EQ(q.uv_grid[i * 2 + k], 2 * q.uv[i * 2 + k] - 1);
      EXPECT_GE(q.uv_grid[i * 2 + k], -1.f);
      EXPECT_LE(q.uv_grid[i * 2 + k], 1.f);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Resolutions, BodyPosmap, ::testing::Values(128, 256));

// Queries at arbitrary surface points (adaptive upsampling) use the pixel queries' UV convention:
// at a 256^2 pixel's own (face, bary) the continuous map gives the snapped value to its rounding.
TEST(BodyQuery, QueriesAtSurfacePointsMatchPixelQueries) {
  const BodyModel m = test::make_chain_body();
  const QuerySet q = make_query_set(rasterize_uv_cpu(m, 256));
  const QuerySet at = make_query_set_at(m, q.face, q.bary);
  ASSERT_EQ(at.size(), q.size());
  EXPECT_EQ(at.face, q.face);
  EXPECT_EQ(at.bary, q.bary);
  for (size_t i = 0; i < q.uv.size(); ++i) {
    ASSERT_NEAR(at.uv[i], q.uv[i], 0.51f / 255.f) << i;
    ASSERT_FLOAT_EQ(at.uv_grid[i], 2 * at.uv[i] - 1);
  }
  EXPECT_THROW(make_query_set_at(m, {m.num_faces()}, {1, 0, 0}), Error);
  EXPECT_THROW(make_query_set_at(m, {0, 1}, {1, 0, 0}), Error);
}

TEST(BodyQuery, DeviceInterpolationOfPositionsNormalsAndWeightsMatchesCpu) {
  Runtime& rt = test::runtime();
  const BodyModel m = test::make_chain_body();
  const QuerySet q = make_query_set(rasterize_uv_cpu(m, 128));
  const int N = q.size(), V = m.num_vertices, J = m.num_joints;
  BodyPoser poser(rt, m);
  const PoseBatch b = some_poses(m, 2);
  Buffer verts, normals, out;
  poser.pose(b, verts, normals);
  const PosedMeshes ref = pose_cpu(m, b);
  BaryInterpolator interp = BaryInterpolator::for_queries(rt, m, q);
  ASSERT_EQ(interp.num_points(), N);
  // Positions, [f][N][3].
  interp.interpolate(verts, 3, b.frames, static_cast<size_t>(V) * 3, out);
  std::vector<float> got = out.to_vector(rt);
  std::vector<float> want = interpolate_cpu(m.faces, ref.vertices.data(), V, 3, b.frames, q.face, q.bary, false);
  for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(got[i], want[i], 2e-6);
  // Normals renormalised, channel-first [f][3][N].
  interp.interpolate(normals, 3, b.frames, static_cast<size_t>(V) * 3, out, true, static_cast<size_t>(3) * N, 1, N);
  got = out.to_vector(rt);
  want = interpolate_cpu(m.faces, ref.normals.data(), V, 3, b.frames, q.face, q.bary, true);
  for (int f = 0; f < b.frames; ++f)
    for (int n = 0; n < N; ++n)
      for (int c = 0; c < 3; ++c) ASSERT_NEAR(got[(f * 3 + c) * N + n], want[(f * N + n) * 3 + c], 2e-6);
  // Skinning weights: shared by all frames (stride 0); rows still sum to 1.
  Buffer w = Buffer::from(rt, m.weights);
  interp.interpolate(w, J, 2, 0, out);
  got = out.to_vector(rt);
  want = interpolate_cpu(m.faces, m.weights.data(), V, J, 1, q.face, q.bary, false);
  for (int f = 0; f < 2; ++f) {
    for (int n = 0; n < N; ++n) {
      float s = 0;
      for (int j = 0; j < J; ++j) {
        ASSERT_NEAR(got[(f * N + n) * J + j], want[n * J + j], 1e-6);
        s += got[(f * N + n) * J + j];
      }
      ASSERT_NEAR(s, 1.f, 1e-5);
    }
  }
}

// The procedural body (~7k vertices, 24 joints, packed atlas): rasters agree, device posmaps match the
// CPU, and sampled posmap pixels lie on the posed surface.
TEST(BodyPosmapProcedural, RasterPosmapAndSurface) {
  Runtime& rt = test::runtime();
  const BodyModel m = make_procedural_body();
  BodyPoser poser(rt, m);
  PoseBatch b;
  b.frames = 2;
  b.poses = test::random_floats(2 * 24 * 3, 77, -0.4f, 0.4f);
  b.trans = {0, 0, 0, 0.2f, 0.1f, -0.1f};
  Buffer verts, normals, maps;
  poser.pose(b, verts, normals);
  const PosedMeshes ref = pose_cpu(m, b);
  for (int R : {128, 256}) {
    const UvRaster cpu = rasterize_uv_cpu(m, R);
    const UvRaster dev = rasterize_uv_device(rt, m, R);
    ASSERT_EQ(cpu.face, dev.face) << R;
    std::cout << "procedural body: " << cpu.covered() << " valid pixels at " << R << "^2 ("
              << 100.0 * cpu.covered() / (R * R) << "%)\n";
    EXPECT_GT(cpu.covered(), R * R / 4);
    BaryInterpolator interp = BaryInterpolator::for_posmap(rt, m, dev);
    interp.interpolate(verts, 3, 2, static_cast<size_t>(m.num_vertices) * 3, maps);
    const std::vector<float> got = maps.to_vector(rt);
    const std::vector<float> want = posmap_cpu(m, cpu, &ref.vertices[m.num_vertices * 3]);
    for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(got[want.size() + i], want[i], 5e-6);
    // Every 53rd valid pixel of frame 1 against all posed faces.
    const auto vert = [&](int i) {
      const float* p = &ref.vertices[(m.num_vertices + i) * 3];
      return Eigen::Vector3d(p[0], p[1], p[2]);
    };
    double worst = 0;
    int k = 0;
    for (int p = 0; p < R * R; ++p) {
      if (cpu.face[p] < 0 || k++ % 53) continue;
      const Eigen::Vector3d x(want[p * 3], want[p * 3 + 1], want[p * 3 + 2]);
      double best = 1e30;
      for (int f = 0; f < m.num_faces() && best > 1e-5; ++f)
        best = std::min(
            best, point_triangle_distance(x, vert(m.faces[f * 3]), vert(m.faces[f * 3 + 1]), vert(m.faces[f * 3 + 2])));
      worst = std::max(worst, best);
    }
    EXPECT_LT(worst, 1e-4) << R;
  }
}

TEST(BodyQuery, MissingOrBrokenAtlasIsRejected) {
  BodyModel m = test::make_chain_body();
  m.uv_faces.pop_back();
  EXPECT_THROW(rasterize_uv_cpu(m, 128), Error);
  m = test::make_chain_body();
  m.uv_faces[5] = 1 << 20;
  try {
    rasterize_uv_cpu(m, 128);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidValue);
    EXPECT_NE(std::string(e.what()).find("uv_faces[5]"), std::string::npos) << e.what();
  }
  m.uvs.clear();
  EXPECT_THROW(rasterize_uv_device(test::runtime(), m, 128), Error);
  EXPECT_THROW(rasterize_uv_cpu(test::make_chain_body(), 0), Error);
}

}  // namespace
}  // namespace skirt::body
