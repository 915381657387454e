// test_mesh_poisson.cpp: screened Poisson reconstruction (lib/mesh). The splat, right-hand-side and
// multigrid transfer kernels against their plain C++ references (and the references against exact
// cases); the multigrid's convergence per V-cycle; the whole device schedule against its host twin; a
// sphere and a torus sampled with normals reconstruct near the analytic surface, closed, edge-manifold
// and outward; the density trim; bad input refused with a clear message.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "base/error.hpp"
#include "body/mesh_topology.hpp"
#include "field/smoother_device.hpp"
#include "mesh/poisson.hpp"
#include "mesh/poisson_device.hpp"
#include "runtime/runtime.hpp"
#include "test_support.hpp"

namespace skirt::mesh {
namespace {

struct Cloud {
  std::vector<float> p, n;
  size_t size() const { return p.size() / 3; }
};

// Fibonacci points on a sphere of radius r at c, normals outward.
Cloud sphere(int count, float r, float cx = 0.f, float cy = 0.f, float cz = 0.f) {
  Cloud c;
  const double ga = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < count; ++i) {
    const double y = 1.0 - 2.0 * (i + 0.5) / count, rr = std::sqrt(1.0 - y * y), t = ga * i;
    const float n[3] = {float(rr * std::cos(t)), float(y), float(rr * std::sin(t))};
    c.p.insert(c.p.end(), {cx + r * n[0], cy + r * n[1], cz + r * n[2]});
    c.n.insert(c.n.end(), n, n + 3);
  }
  return c;
}

// Random points on a torus (major R about the y axis, minor r), area-uniform, normals outward.
Cloud torus(int count, float R, float r, uint32_t seed = 5) {
  Cloud c;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  while (static_cast<int>(c.size()) < count) {
    const float a = 2.f * float(M_PI) * u(rng), b = 2.f * float(M_PI) * u(rng);
    if (u(rng) * (R + r) > R + r * std::cos(b)) continue;  // area element (R + r cos b)
    const float n[3] = {std::cos(b) * std::cos(a), std::sin(b), std::cos(b) * std::sin(a)};
    c.p.insert(c.p.end(), {(R + r * std::cos(b)) * std::cos(a), r * std::sin(b), (R + r * std::cos(b)) * std::sin(a)});
    c.n.insert(c.n.end(), n, n + 3);
  }
  return c;
}

double signed_volume(const body::TriMesh& m) {
  double v = 0.0;
  for (int t = 0; t < m.num_faces(); ++t) {
    const float* a = m.v.data() + 3 * m.f[3 * t];
    const float* b = m.v.data() + 3 * m.f[3 * t + 1];
    const float* c = m.v.data() + 3 * m.f[3 * t + 2];
    v += (a[0] * (double(b[1]) * c[2] - double(b[2]) * c[1]) - a[1] * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
          a[2] * (double(b[0]) * c[1] - double(b[1]) * c[0])) /
         6.0;
  }
  return v;
}

// Fraction of faces whose normal agrees (positive dot) with the outward direction given at its centroid.
template <class F>
double outward_fraction(const body::TriMesh& m, F outward) {
  int good = 0;
  for (int t = 0; t < m.num_faces(); ++t) {
    const float* a = m.v.data() + 3 * m.f[3 * t];
    const float* b = m.v.data() + 3 * m.f[3 * t + 1];
    const float* c = m.v.data() + 3 * m.f[3 * t + 2];
    const float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const float nrm[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const float cen[3] = {(a[0] + b[0] + c[0]) / 3, (a[1] + b[1] + c[1]) / 3, (a[2] + b[2] + c[2]) / 3};
    float o[3];
    outward(cen, o);
    good += nrm[0] * o[0] + nrm[1] * o[1] + nrm[2] * o[2] > 0.f;
  }
  return double(good) / std::max(m.num_faces(), 1);
}

void expect_watertight(const body::TriMesh& m, int euler) {
  const body::MeshTopology t = body::analyse_topology(m.f, m.num_vertices());
  EXPECT_GT(t.num_faces, 100);
  EXPECT_EQ(t.boundary_edges, 0);  // every edge in exactly two faces
  EXPECT_EQ(t.nonmanifold_edges, 0);
  EXPECT_EQ(t.misoriented_edges, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, euler);
}

TEST(MeshPoisson, SplatKernelMatchesHost) {
  const Cloud c = torus(3000, 0.6f, 0.25f);
  PoissonConfig cfg;
  cfg.resolution = 23;
  const field::GridSpec g = poisson_fine_grid(c.p.data(), c.n.data(), c.size(), cfg);
  const SplatEntries e = splat_entries(g, c.p.data(), c.n.data(), c.size());
  EXPECT_GT(e.occupied, 100);
  EXPECT_LE(e.voxel.size(), 8u * 3000u);
  for (size_t i = 1; i < e.voxel.size(); ++i) ASSERT_LT(e.voxel[i - 1], e.voxel[i]);
  const std::vector<float> dev = splat_device(test::runtime(), g, e),
                           host = splat_host(g, c.p.data(), c.n.data(), c.size());
  ASSERT_EQ(dev.size(), host.size());
  double total = 0.0, maxd = 0.0;
  for (size_t i = 0; i < dev.size(); ++i) maxd = std::max(maxd, double(std::fabs(dev[i] - host[i])));
  for (size_t i = 3 * g.voxels(); i < host.size(); ++i) total += host[i];
  EXPECT_LT(maxd, 1e-4);
  EXPECT_NEAR(total, 3000.0, 0.05);  // trilinear weights of a point sum to 1
}

TEST(MeshPoisson, RhsKernelMatchesHost) {
  const Cloud c = sphere(2000, 0.5f);
  PoissonConfig cfg;
  cfg.resolution = 19;
  Runtime& rt = test::runtime();
  const field::GridSpec g = poisson_fine_grid(c.p.data(), c.n.data(), c.size(), cfg);
  const SplatEntries e = splat_entries(g, c.p.data(), c.n.data(), c.size());
  Buffer splat = splat_device_buffer(rt, g, e);
  Buffer anchor, keep;
  poisson_rhs_device(rt, g, splat, 0.37f, 2.5f, anchor, keep);
  const std::vector<float> da = field::unpad_rows(anchor.to_vector(rt), g.n[0]);
  const std::vector<float> dk = field::unpad_rows(keep.to_vector(rt), g.n[0]);
  // The replicated columns hold copies of the border voxels.
  const std::vector<float> pk = keep.to_vector(rt);
  EXPECT_EQ(pk[0], pk[2]);
  EXPECT_EQ(pk[g.n[0] + 3], pk[g.n[0] + 1]);
  std::vector<float> ha, hk;
  poisson_rhs_host(g, splat.to_vector(rt), 0.37f, 2.5f, ha, hk);
  double maxa = 0.0, maxk = 0.0, amax = 0.0;
  for (size_t v = 0; v < ha.size(); ++v) {
    maxa = std::max(maxa, double(std::fabs(da[v] - ha[v])));
    maxk = std::max(maxk, double(std::fabs(dk[v] - hk[v])));
    amax = std::max(amax, double(std::fabs(ha[v])));
  }
  EXPECT_GT(amax, 1e-3);
  EXPECT_LT(maxa, 1e-5 * std::max(1.0, amax));
  EXPECT_LT(maxk, 1e-6);
}

// Two nested grids with odd sizes (partial work-groups), 20x12x8 fine cells.
field::GridSpec nested_fine() {
  field::GridSpec g;
  g.lo = {-0.5f, -0.3f, -0.2f};
  g.hi = {0.5f, 0.3f, 0.2f};
  g.n = {21, 13, 9};
  return g;
}

std::vector<float> positive_floats(size_t n, uint32_t seed) { return test::random_floats(n, seed, 0.2f, 1.f); }

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0.f;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

TEST(MeshPoisson, GridsNest) {
  const Cloud c = sphere(500, 0.5f);
  PoissonConfig cfg;
  cfg.resolution = 50;
  int levels = 0;
  const field::GridSpec g = poisson_fine_grid(c.p.data(), c.n.data(), c.size(), cfg, &levels);
  EXPECT_EQ(levels, 3);  // 62 cells: the coarsest is at least 8 cells thin
  const std::vector<field::GridSpec> grids = poisson_grids(g, levels);
  ASSERT_EQ(grids.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ((g.n[k] - 1) % 4, 0);
    EXPECT_EQ(grids[0].n[k] - 1, (g.n[k] - 1) / 4);
    EXPECT_NEAR(grids[0].spacing(k), 4.f * g.spacing(k), 1e-6f);
    EXPECT_EQ(grids[0].lo[k], g.lo[k]);
  }
}

TEST(MeshPoisson, TransferReferencesAreExactOnSimpleFields) {
  const field::GridSpec f = nested_fine(), c = poisson_grids(f, 2)[0];
  // Trilinear prolongation reproduces a linear field.
  std::vector<float> lin(c.voxels()), up;
  for (int z = 0; z < c.n[2]; ++z)
    for (int y = 0; y < c.n[1]; ++y)
      for (int x = 0; x < c.n[0]; ++x) lin[c.index(x, y, z)] = 0.3f * x - 0.2f * y + 0.7f * z;
  prolong_host(c, lin, f, up, false);
  for (int z = 0; z < f.n[2]; ++z)
    for (int y = 0; y < f.n[1]; ++y)
      for (int x = 0; x < f.n[0]; ++x)
        ASSERT_NEAR(up[f.index(x, y, z)], 0.15f * x - 0.1f * y + 0.35f * z, 1e-5f) << x << " " << y << " " << z;
  prolong_host(c, lin, f, up, true);  // add: twice the field
  EXPECT_NEAR(up[f.index(7, 5, 3)], 2.f * (1.05f - 0.5f + 1.05f), 1e-5f);
  // A constant residual restricts to keep_c * scale * r everywhere, borders included.
  const std::vector<float> keep_f = positive_floats(f.voxels(), 3), keep_c = positive_floats(c.voxels(), 4);
  std::vector<float> upd(f.voxels());
  for (size_t v = 0; v < upd.size(); ++v) upd[v] = 0.5f * keep_f[v];  // r = 0.5
  const std::vector<float> a = restrict_residual_host(f, upd, keep_f, c, keep_c, 4.f);
  for (size_t v = 0; v < a.size(); ++v) ASSERT_NEAR(a[v], 2.f * keep_c[v], 1e-5f) << v;
  EXPECT_THROW(prolong_host(f, up, c, lin, false), Error);  // not nested
}

TEST(MeshPoisson, RestrictKernelMatchesHost) {
  Runtime& rt = test::runtime();
  const field::GridSpec f = nested_fine(), c = poisson_grids(f, 2)[0];
  const std::vector<float> upd = test::random_floats(f.voxels(), 11), keep_f = positive_floats(f.voxels(), 12),
                           keep_c = positive_floats(c.voxels(), 13);
  Buffer du = Buffer::from(rt, field::pad_rows(upd, f.n[0])), dkf = Buffer::from(rt, field::pad_rows(keep_f, f.n[0])),
         dkc = Buffer::from(rt, field::pad_rows(keep_c, c.n[0]));
  Buffer da(rt, (c.n[0] + 4) * c.n[1] * c.n[2] * sizeof(float));
  restrict_residual_device(rt, f, du, dkf, c, dkc, 4.f, da);
  const std::vector<float> padded = da.to_vector(rt), host = restrict_residual_host(f, upd, keep_f, c, keep_c, 4.f);
  EXPECT_LT(max_abs_diff(field::unpad_rows(padded, c.n[0]), host), 1e-5f);
  const std::vector<float> hp = field::pad_rows(host, c.n[0]);
  EXPECT_LT(max_abs_diff(padded, hp), 1e-5f);  // the replicated columns too
  float big = 0.f;
  for (float x : host) big = std::max(big, std::fabs(x));
  EXPECT_GT(big, 0.1f);
}

TEST(MeshPoisson, ProlongKernelMatchesHost) {
  Runtime& rt = test::runtime();
  const field::GridSpec f = nested_fine(), c = poisson_grids(f, 2)[0];
  const std::vector<float> e = test::random_floats(c.voxels(), 21), base = test::random_floats(f.voxels(), 22);
  Buffer de = Buffer::from(rt, field::pad_rows(e, c.n[0]));
  for (bool add : {false, true}) {
    std::vector<float> host = base;
    prolong_host(c, e, f, host, add);
    Buffer dc = Buffer::from(rt, field::pad_rows(base, f.n[0]));
    prolong_device(rt, c, de, f, dc, add);
    EXPECT_LT(max_abs_diff(dc.to_vector(rt), field::pad_rows(host, f.n[0])), 1e-5f) << "add " << add;
    EXPECT_GT(max_abs_diff(host, base), 0.1f);
  }
}

TEST(MeshPoisson, SumSquaresKernelMatchesHost) {
  Runtime& rt = test::runtime();
  const field::GridSpec f = nested_fine();
  const std::vector<float> a = test::random_floats(f.voxels(), 31), k = positive_floats(f.voxels(), 32);
  double host = 0.0;
  for (size_t v = 0; v < a.size(); ++v) host += double(a[v] / k[v]) * (a[v] / k[v]);
  std::vector<float> pa = field::pad_rows(a, f.n[0]);
  for (size_t r = 0; r < pa.size() / (f.n[0] + 4); ++r) pa[r * (f.n[0] + 4)] = 1e6f;  // padding is not counted
  const double dev = sum_squares_device(rt, f, Buffer::from(rt, pa), Buffer::from(rt, field::pad_rows(k, f.n[0])));
  EXPECT_GT(host, 100.0);
  EXPECT_NEAR(dev, host, 1e-5 * host);
}

// FMG with V-cycles: the residual falls by a stated factor per cycle on every level but the coarsest
// (slowest on the small grids, where the 5^3 stencil spans a quarter of the grid: 2.8x per cycle at 19^3,
// 8x on the fine 73^3).
TEST(MeshPoisson, VCyclesReduceTheResidual) {
  const Cloud c = sphere(6000, 0.3f);
  PoissonConfig cfg;
  cfg.cell = 0.01f;  // 73^3 voxels, 4 levels
  cfg.residual_tolerance = 0.f;
  std::vector<PoissonReport> reps;
  for (int cycles : {1, 3}) {
    cfg.max_cycles = cycles;
    reps.emplace_back();
    poisson_reconstruct(test::runtime(), c.p.data(), c.n.data(), c.size(), cfg, &reps.back());
  }
  ASSERT_EQ(reps[0].levels.size(), 4u);
  for (size_t l = 1; l < reps[0].levels.size(); ++l) {
    const float r1 = reps[0].levels[l].residual, r3 = reps[1].levels[l].residual;
    std::printf("level %zu: residual after 1 cycle %.2e, after 3 %.2e\n", l, r1, r3);
    EXPECT_EQ(reps[1].levels[l].cycles, 3);
    EXPECT_LT(r3, r1 / 4.f);  // at least 2x per cycle
  }
  // On the fine grid one cycle after the interpolated coarse solution already meets the default tolerance
  // within a factor of 2, and each further cycle divides the residual by 5 or more.
  EXPECT_LT(reps[0].levels.back().residual, 2.f * PoissonConfig{}.residual_tolerance);
  EXPECT_LT(reps[1].levels.back().residual, reps[0].levels.back().residual / 25.f);
}

TEST(MeshPoisson, DeviceScheduleMatchesHost) {
  const Cloud c = sphere(1500, 0.5f);
  PoissonConfig cfg;
  cfg.resolution = 26;
  cfg.margin = 3;
  cfg.levels = 3;
  PoissonReport rd, rh;
  const body::TriMesh md = poisson_reconstruct(test::runtime(), c.p.data(), c.n.data(), c.size(), cfg, &rd);
  const body::TriMesh mh = poisson_reconstruct_host(c.p.data(), c.n.data(), c.size(), cfg, &rh);
  for (size_t l = 0; l < rd.levels.size(); ++l)
    std::printf("level %zu: %dx%dx%d, cycles device %d host %d, passes %d / %d, residual %.2e / %.2e\n", l,
                rd.levels[l].grid.n[0], rd.levels[l].grid.n[1], rd.levels[l].grid.n[2], rd.levels[l].cycles,
                rh.levels[l].cycles, rd.levels[l].passes, rh.levels[l].passes, rd.levels[l].residual,
                rh.levels[l].residual);
  ASSERT_EQ(rd.levels.size(), 3u);
  ASSERT_EQ(rd.levels.size(), rh.levels.size());
  for (size_t l = 0; l < rd.levels.size(); ++l) {
    EXPECT_EQ(rd.levels[l].cycles, rh.levels[l].cycles);
    EXPECT_NEAR(rd.levels[l].residual, rh.levels[l].residual, 0.05f * rh.levels[l].residual + 1e-6f);
  }
  EXPECT_GE(rd.levels.back().cycles, 1);
  EXPECT_NEAR(rd.iso, rh.iso, 1e-3);
  EXPECT_NEAR(md.num_faces(), mh.num_faces(), 0.002 * mh.num_faces());
  EXPECT_NEAR(signed_volume(md), signed_volume(mh), 1e-3 * signed_volume(mh));
}

TEST(MeshPoisson, SphereIsCloseWatertightAndOutward) {
  const float r = 0.3f;
  const Cloud c = sphere(6000, r, 0.1f, 1.0f, -0.2f);
  PoissonConfig cfg;
  cfg.cell = 0.015f;  // 40 cells across
  PoissonReport rep;
  const body::TriMesh m = poisson_reconstruct(test::runtime(), c.p.data(), c.n.data(), c.size(), cfg, &rep);
  expect_watertight(m, 2);
  double maxd = 0.0, sumd = 0.0;
  for (int i = 0; i < m.num_vertices(); ++i) {
    const float* v = m.v.data() + 3 * i;
    const double d = std::fabs(std::hypot(v[0] - 0.1, v[1] - 1.0, v[2] + 0.2) - r);
    maxd = std::max(maxd, d);
    sumd += d;
  }
  std::printf("sphere: %d faces, max %.4f mean %.4f (cells), volume %.4f of exact, %.2f s\n", m.num_faces(),
              maxd / cfg.cell, sumd / m.num_vertices() / cfg.cell, signed_volume(m) / (4.0 / 3.0 * M_PI * r * r * r),
              rep.seconds);
  // Stated bound: every vertex within 0.2 cells of the sphere, 0.05 cells on average (multigrid solve,
  // screening 64: 0.08 and 0.016 measured; the single-grid Jacobi schedule needed 0.4 and 0.15).
  EXPECT_LT(maxd, 0.2 * cfg.cell) << "mean " << sumd / m.num_vertices();
  EXPECT_LT(sumd / m.num_vertices(), 0.05 * cfg.cell);
  const double vol = signed_volume(m), exact = 4.0 / 3.0 * M_PI * r * r * r;
  EXPECT_GT(vol, 0.0);
  EXPECT_NEAR(vol, exact, 0.03 * exact);
  EXPECT_EQ(outward_fraction(m,
                             [](const float* p, float* o) {
                               o[0] = p[0] - 0.1f;
                               o[1] = p[1] - 1.0f;
                               o[2] = p[2] + 0.2f;
                             }),
            1.0);
}

TEST(MeshPoisson, TorusIsCloseWatertightAndOutward) {
  const float R = 0.5f, r = 0.2f;
  const Cloud c = torus(12000, R, r);
  PoissonConfig cfg;
  cfg.cell = 0.02f;
  const body::TriMesh m = poisson_reconstruct(test::runtime(), c.p.data(), c.n.data(), c.size(), cfg);
  expect_watertight(m, 0);  // genus 1
  double maxd = 0.0, sumd = 0.0;
  for (int i = 0; i < m.num_vertices(); ++i) {
    const float* v = m.v.data() + 3 * i;
    const double d = std::fabs(std::hypot(std::hypot(v[0], v[2]) - R, v[1]) - r);
    maxd = std::max(maxd, d);
    sumd += d;
  }
  std::printf("torus: %d faces, max %.4f mean %.4f cells\n", m.num_faces(), maxd / cfg.cell,
              sumd / m.num_vertices() / cfg.cell);
  // Stated bound: half a cell (random, not blue-noise, samples, about one per cell: the worst vertex sits
  // where they leave a gap, and stays near 0.43 cells whatever the solver), 0.1 cells on average.
  EXPECT_LT(maxd, 0.5 * cfg.cell);
  EXPECT_LT(sumd / m.num_vertices(), 0.1 * cfg.cell);
  EXPECT_GT(signed_volume(m), 0.0);
  EXPECT_EQ(outward_fraction(m,
                             [&](const float* p, float* o) {
                               const float rho = std::hypot(p[0], p[2]);
                               o[0] = p[0] - R * p[0] / rho;
                               o[1] = p[1];
                               o[2] = p[2] - R * p[2] / rho;
                             }),
            1.0);
}

TEST(MeshPoisson, TrimDropsFacesAwayFromTheSamples) {
  Cloud c = sphere(6000, 0.3f), half;
  for (size_t i = 0; i < c.size(); ++i)
    if (c.p[3 * i + 1] > 0.f) {
      half.p.insert(half.p.end(), c.p.begin() + 3 * i, c.p.begin() + 3 * i + 3);
      half.n.insert(half.n.end(), c.n.begin() + 3 * i, c.n.begin() + 3 * i + 3);
    }
  PoissonConfig cfg;
  cfg.cell = 0.015f;
  const body::TriMesh full = poisson_reconstruct(test::runtime(), half.p.data(), half.n.data(), half.size(), cfg);
  float ymin_full = 1e9f;
  for (int i = 0; i < full.num_vertices(); ++i) ymin_full = std::min(ymin_full, full.v[3 * i + 1]);
  cfg.trim = 0.2f;
  PoissonReport rep;
  const body::TriMesh m = poisson_reconstruct(test::runtime(), half.p.data(), half.n.data(), half.size(), cfg, &rep);
  EXPECT_GT(rep.trimmed_faces, 0);
  EXPECT_EQ(rep.trimmed_faces, full.num_faces() - m.num_faces());
  float ymin = 1e9f;
  for (int i = 0; i < m.num_vertices(); ++i) ymin = std::min(ymin, m.v[3 * i + 1]);
  EXPECT_LT(ymin_full, -0.05f);  // untrimmed: the open side is closed by a made-up cap
  EXPECT_GT(ymin, -0.03f);       // trimmed: the cap far from samples is gone
  EXPECT_GT(body::analyse_topology(m.f, m.num_vertices()).boundary_edges, 0);
}

TEST(MeshPoisson, BadInputIsRefused) {
  Runtime& rt = test::runtime();
  const Cloud c = sphere(100, 1.f);
  PoissonConfig cfg;
  cfg.resolution = 8;
  auto run = [&](const std::vector<float>& p, const float* n, size_t count) {
    return [&, p, n, count]() { poisson_reconstruct(rt, p.data(), n, count, cfg); };
  };
  test::expect_error(run(c.p, c.n.data(), 3), ErrorCode::kInvalidArgument, {"at least 4 points", "got 3"});
  test::expect_error(run(c.p, nullptr, c.size()), ErrorCode::kInvalidArgument, {"no normals"});
  std::vector<float> nan = c.p;
  nan[3 * 7 + 1] = NAN;
  test::expect_error(run(nan, c.n.data(), c.size()), ErrorCode::kInvalidValue, {"point 7", "non-finite"});
  std::vector<float> nn = c.n;
  nn[3 * 9] = nn[3 * 9 + 1] = nn[3 * 9 + 2] = 0.f;
  test::expect_error(run(c.p, nn.data(), c.size()), ErrorCode::kInvalidArgument, {"point 9", "zero normal"});
  const std::vector<float> same(3 * 10, 0.25f);
  test::expect_error(run(same, c.n.data(), 10), ErrorCode::kInvalidArgument, {"all points are equal"});
  cfg.resolution = 0;
  cfg.cell = 1e-4f;
  test::expect_error(run(c.p, c.n.data(), c.size()), ErrorCode::kInvalidArgument, {"max_voxels", "larger cell"});
}

}  // namespace
}  // namespace skirt::mesh
