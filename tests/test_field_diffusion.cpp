// test_field_diffusion.cpp: exact closest points, the BVH against brute force, and the nearest-surface
// diffusion of skinning weights onto a grid (simplex rows, agreement with brute force, bad input).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "base/error.hpp"
#include "body/procedural_body.hpp"
#include "field/closest_point.hpp"
#include "field/diffusion.hpp"
#include "field/inside_mask.hpp"
#include "field/triangle_bvh.hpp"
#include "test_field_support.hpp"
#include "test_support.hpp"

namespace skirt::field {
namespace {

// Minimum distance over a dense barycentric sampling of the triangle (an upper bound of the truth).
float sampled_dist2(const float* p, const float* a, const float* b, const float* c, int n) {
  float best = 1e30f;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const float u = float(i) / n, v = float(j) / n, w = 1.f - u - v;
      float d2 = 0.f;
      for (int k = 0; k < 3; ++k) {
        const float q = w * a[k] + u * b[k] + v * c[k] - p[k];
        d2 += q * q;
      }
      best = std::min(best, d2);
    }
  return best;
}

TEST(FieldClosestPoint, MatchesDenseSamplingOnRandomTriangles) {
  const std::vector<float> r = test::random_floats(200 * 12, 7);
  for (int t = 0; t < 200; ++t) {
    const float* a = &r[t * 12];
    const float* b = a + 3;
    const float* c = a + 6;
    const float p[3] = {2 * a[9], 2 * a[10], 2 * a[11]};
    const TriangleHit h = closest_point_on_triangle(p, a, b, c);
    EXPECT_NEAR(h.bary[0] + h.bary[1] + h.bary[2], 1.f, 1e-5f);
    for (float x : h.bary) EXPECT_GE(x, 0.f);
    const float s = sampled_dist2(p, a, b, c, 200);
    // Exact: never above the sampled minimum, and close to it (the sampling step is 1/200 of an edge).
    EXPECT_LE(h.dist2, s + 1e-6f);
    EXPECT_GE(std::sqrt(h.dist2), std::sqrt(s) - 0.03f);
  }
}

TEST(FieldClosestPoint, DegenerateTrianglesStayFinite) {
  const float a[3] = {0, 0, 0}, b[3] = {1, 0, 0}, c[3] = {2, 0, 0};  // collinear
  const float p[3] = {1.5f, 1.f, 0.f};
  const TriangleHit h = closest_point_on_triangle(p, a, b, c);
  EXPECT_NEAR(h.dist2, 1.f, 1e-6f);
  const float d[3] = {0.5f, 0.5f, 0.5f};  // all three vertices equal
  const TriangleHit g = closest_point_on_triangle(p, d, d, d);
  EXPECT_NEAR(g.dist2, 1.f + 0.25f + 0.25f, 1e-6f);
}

TEST(FieldBvh, EqualsBruteForceAroundTheBody) {
  const body::BodyModel body = test::two_leg_body();
  const TriangleBvh bvh(body.vertices, body.faces);
  std::mt19937 gen(3);
  std::uniform_real_distribution<float> ux(-0.5f, 0.5f), uy(-1.2f, 0.4f), uz(-0.4f, 0.4f);
  int hint = -1;
  for (int i = 0; i < 3000; ++i) {
    const float p[3] = {ux(gen), uy(gen), uz(gen)};
    const MeshHit a = bvh.closest(p, i % 2 ? hint : -1), b = bvh.closest_brute_force(p);
    ASSERT_EQ(a.dist2, b.dist2) << "query " << i;
    EXPECT_EQ(a.face, b.face) << "query " << i;  // ties resolve to the lowest face index in both
    hint = (i * 37) % bvh.num_faces();           // an arbitrary, usually bad, hint must not change the answer
  }
}

TEST(FieldDiffusion, BvhEqualsBruteForceOnAGrid) {
  const body::BodyModel body = test::two_leg_body();
  GridSpec g;
  g.lo = {-0.4f, -1.f, -0.3f};
  g.hi = {0.4f, 0.3f, 0.3f};
  g.n = {20, 24, 12};
  const DiffusedField a = diffuse_weights(body, g, ClosestSearch::kBvh, 2);
  const DiffusedField b = diffuse_weights(body, g, ClosestSearch::kBruteForce, 1);
  ASSERT_EQ(a.weights.size(), b.weights.size());
  for (size_t v = 0; v < a.distance.size(); ++v) ASSERT_EQ(a.distance[v], b.distance[v]) << "voxel " << v;
  for (size_t i = 0; i < a.weights.size(); ++i) ASSERT_EQ(a.weights[i], b.weights[i]) << "entry " << i;
}

TEST(FieldDiffusion, RowsAreOnTheSimplexAndDistancesAreExact) {
  const body::BodyModel body = test::two_leg_body();
  GridSpec g;  // the reference grid
  const DiffusedField f = diffuse_weights(body, g);
  const size_t nvox = g.voxels();
  double worst = 0.0;
  for (size_t v = 0; v < nvox; ++v) {
    double s = 0.0;
    for (int j = 0; j < f.num_joints; ++j) {
      const float w = f.weights[j * nvox + v];
      ASSERT_GE(w, 0.f);
      s += w;
    }
    worst = std::max(worst, std::fabs(s - 1.0));
  }
  EXPECT_LT(worst, 1e-5);
  // The far corner (1, 1, 0.4) is nearest to the pelvis cylinder's cap edge (0.17, radius 0.12 at y=0):
  // distance sqrt(0.83^2 + ...) computed exactly for the cap rim vertex direction is bounded below by
  // the distance to the cylinder's bounding box and above by the distance to its rim vertex at angle 0.
  const float d = f.distance[g.index(127, 127, 50)];
  const float box =
      std::sqrt((1.f - 0.17f) * (1.f - 0.17f) + (1.f - 0.12f) * (1.f - 0.12f) + (0.4f - 0.12f) * (0.4f - 0.12f));
  EXPECT_GE(d, box - 1e-4f);
  EXPECT_LE(d, std::sqrt(0.83f * 0.83f + 0.88f * 0.88f + 0.4f * 0.4f));
}

// Inside/outside by scanline winding numbers against the analytic solids of the two-leg body (voxels
// within 5 mm of a surface are skipped: the mesh is a 24-gon approximation of the cylinders).
TEST(FieldInsideMask, MatchesTheAnalyticSolids) {
  const body::BodyModel body = test::two_leg_body();
  GridSpec g;
  g.lo = {-0.3f, -1.f, -0.2f};
  g.hi = {0.3f, 0.2f, 0.2f};
  g.n = {61, 97, 41};
  const std::vector<uint8_t> m = inside_mask(body.vertices, body.faces, g);
  const float apothem = 0.06f * std::cos(3.14159265f / 24), apothem_p = 0.12f * std::cos(3.14159265f / 24);
  int checked = 0, inside = 0;
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y)
      for (int x = 0; x < g.n[0]; ++x) {
        const float px = g.coord(0, x), py = g.coord(1, y), pz = g.coord(2, z);
        // Signed distance-like margins to each solid (negative inside).
        auto leg = [&](float cx) {
          const float r = std::hypot(px - cx, pz);
          return std::max({r - apothem, -0.9f - py, py + 0.05f});
        };
        const float pel = std::max(std::hypot(py, pz) - apothem_p, std::fabs(px) - 0.17f);
        const float sd = std::min({leg(0.1f), leg(-0.1f), pel});
        const float r_out = std::min({std::max({std::hypot(px - 0.1f, pz) - 0.06f, -0.9f - py, py + 0.05f}),
                                      std::max({std::hypot(px + 0.1f, pz) - 0.06f, -0.9f - py, py + 0.05f}),
                                      std::max(std::hypot(py, pz) - 0.12f, std::fabs(px) - 0.17f)});
        if (sd > -0.005f && r_out < 0.005f) continue;  // between the inscribed and circumscribed solids
        ++checked;
        const bool expect = sd < 0.f;
        inside += expect;
        ASSERT_EQ(m[g.index(x, y, z)], expect ? 1 : 0) << "voxel (" << px << ", " << py << ", " << pz << ")";
      }
  EXPECT_GT(checked, 200000);
  EXPECT_GT(inside, 5000);
}

// The procedural body: the inside voxels' volume matches the mesh's signed volume.
TEST(FieldInsideMask, ProceduralBodyVolume) {
  const body::BodyModel b = body::make_procedural_body();
  double vol = 0.0;
  for (int f = 0; f < b.num_faces(); ++f) {
    const float* p = &b.vertices[b.faces[f * 3] * 3];
    const float* q = &b.vertices[b.faces[f * 3 + 1] * 3];
    const float* r = &b.vertices[b.faces[f * 3 + 2] * 3];
    vol +=
        (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) + p[2] * (q[0] * r[1] - q[1] * r[0])) /
        6.0;
  }
  GridSpec g;  // the reference grid
  const std::vector<uint8_t> m = inside_mask(b.vertices, b.faces, g);
  size_t n = 0;
  for (uint8_t x : m) n += x;
  const double voxel = double(g.spacing(0)) * g.spacing(1) * g.spacing(2);
  EXPECT_GT(vol, 0.03);  // outward faces give a positive volume (about 60 litres)
  EXPECT_NEAR(n * voxel, vol, 0.05 * vol);
}

TEST(FieldDiffusion, RejectsBadBodies) {
  body::BodyModel b = test::two_leg_body();
  GridSpec g;
  g.n = {8, 8, 8};
  body::BodyModel w = b;
  w.weights.pop_back();
  EXPECT_THROW(diffuse_weights(w, g), Error);
  body::BodyModel f = b;
  f.faces[5] = b.num_vertices + 3;
  try {
    diffuse_weights(f, g);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("face 1"), std::string::npos) << e.what();
  }
  body::BodyModel neg = b;
  neg.weights[4] = -0.5f;
  EXPECT_THROW(diffuse_weights(neg, g), Error);
  GridSpec bad = g;
  bad.n[2] = 1;
  EXPECT_THROW(diffuse_weights(b, bad), Error);
}

}  // namespace
}  // namespace skirt::field
