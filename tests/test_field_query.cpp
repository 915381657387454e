// test_field_query.cpp: trilinear field queries in physical coordinates: exact on affine fields
// (which catches any axis mis-mapping such as the reference's z scaling), border clamping,
// renormalisation, and the device kernel against the host.
#include <gtest/gtest.h>

#include <cmath>

#include "field/field_query.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

namespace skirt::field {
namespace {

GridSpec small_grid() {
  GridSpec g;
  g.lo = {-1.f, -1.f, -0.4f};
  g.hi = {1.f, 1.f, 0.4f};
  g.n = {17, 13, 9};
  return g;
}

// Two joints: w0 = affine function of (x, y, z) kept in [0.1, 0.9] over the grid, w1 = 1 - w0.
float affine(float x, float y, float z) { return 0.5f + 0.1f * x - 0.15f * y + 0.7f * z; }

std::vector<float> affine_field(const GridSpec& g) {
  const size_t nvox = g.voxels();
  std::vector<float> f(2 * nvox);
  for (int z = 0; z < g.n[2]; ++z)
    for (int y = 0; y < g.n[1]; ++y)
      for (int x = 0; x < g.n[0]; ++x) {
        const size_t v = g.index(x, y, z);
        f[v] = affine(g.coord(0, x), g.coord(1, y), g.coord(2, z));
        f[nvox + v] = 1.f - f[v];
      }
  return f;
}

TEST(FieldQuery, ReproducesAffineFieldsInPhysicalCoordinates) {
  const GridSpec g = small_grid();
  const std::vector<float> f = affine_field(g);
  const int n = 500, n_pad = 512;
  const std::vector<float> r = test::random_floats(3 * n_pad, 11);
  std::vector<float> p(3 * n_pad);
  for (int i = 0; i < n_pad; ++i) {
    p[i] = r[i];                                 // x in [-1, 1]
    p[n_pad + i] = r[n_pad + i];                 // y in [-1, 1]
    p[2 * n_pad + i] = 0.4f * r[2 * n_pad + i];  // z in [-0.4, 0.4]: the grid's physical extent
  }
  std::vector<float> out(2 * n_pad, -7.f);
  query_field_host(g, 2, f.data(), p.data(), n, n_pad, out.data());
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(out[i], affine(p[i], p[n_pad + i], p[2 * n_pad + i]), 2e-6f) << i;
    EXPECT_NEAR(out[i] + out[n_pad + i], 1.f, 1e-6f);
  }
  for (int i = n; i < n_pad; ++i) EXPECT_EQ(out[i], -7.f) << "padding must stay untouched";
}

TEST(FieldQuery, ClampsToTheBorderAndRenormalises) {
  const GridSpec g = small_grid();
  std::vector<float> f = affine_field(g);
  for (float& x : f) x *= 3.f;  // rows summing to 3: queries must come back summing to 1
  const int n = 4;
  // Far outside in x, y and z, a NaN coordinate, and the upper corner itself.
  const std::vector<float> pts = {5.f,  -3.f, NAN,   1.f,  // x
                                  0.2f, -9.f, 0.f,   1.f,  // y
                                  0.1f, 2.f,  -0.4f, 0.4f};
  std::vector<float> out(2 * n);
  query_field_host(g, 2, f.data(), pts.data(), n, n, out.data());
  EXPECT_NEAR(out[0], affine(1.f, 0.2f, 0.1f), 2e-6f);
  EXPECT_NEAR(out[1], affine(-1.f, -1.f, 0.4f), 2e-6f);
  EXPECT_NEAR(out[2], affine(-1.f, 0.f, -0.4f), 2e-6f);  // NaN goes to the lower border
  EXPECT_NEAR(out[3], affine(1.f, 1.f, 0.4f), 2e-6f);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(out[i] + out[n + i], 1.f, 1e-6f);
}

TEST(FieldQuery, DeviceMatchesHost) {
  Runtime& rt = test::runtime();
  GridSpec g = small_grid();
  const int J = 5;
  std::vector<float> f = test::random_floats(g.voxels() * J, 5, 0.f, 1.f);
  const int n = 1000, n_pad = 1024;
  std::vector<float> p = test::random_floats(3 * n_pad, 9, -1.3f, 1.3f);  // some outside the grid
  p[7] = NAN;
  std::vector<float> host(J * n_pad, 0.f);
  query_field_host(g, J, f.data(), p.data(), n, n_pad, host.data());
  Buffer fb = Buffer::from(rt, f), pb = Buffer::from(rt, p), ob = Buffer::from(rt, std::vector<float>(J * n_pad, 0.f));
  query_field_device(rt, g, J, fb.mem(), pb.mem(), n, n_pad, ob.mem());
  const std::vector<float> dev = ob.to_vector(rt);
  for (int j = 0; j < J; ++j)
    for (int i = 0; i < n_pad; ++i) ASSERT_NEAR(dev[j * n_pad + i], host[j * n_pad + i], 2e-6f) << j << "," << i;
}

TEST(FieldQuery, RejectsBadSizes) {
  const GridSpec g = small_grid();
  std::vector<float> f(g.voxels()), p(3), o(1);
  EXPECT_THROW(query_field_host(g, 1, f.data(), p.data(), 2, 1, o.data()), Error);
  GridSpec bad = g;
  bad.hi[1] = bad.lo[1];
  EXPECT_THROW(query_field_host(bad, 1, f.data(), p.data(), 1, 1, o.data()), Error);
}

}  // namespace
}  // namespace skirt::field
