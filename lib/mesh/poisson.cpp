// poisson.cpp: the full-multigrid schedule of the screened Poisson reconstruction (poisson.hpp), run by
// a PoissonBackend (poisson_backend.hpp: the device, or plain C++ for tests); then the iso-value, marching
// cubes and the optional density trim, shared by both.
#include "mesh/poisson.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "base/clock.hpp"
#include "base/error.hpp"
#include "mesh/poisson_backend.hpp"

namespace skirt::mesh {
namespace {

// 1.008 h^2: (mean of the 124 neighbours) - centre ~ 1.008 h^2 lap (field/smoother.hpp).
constexpr float kBoxLap = 1.008f;

float level_h(const field::GridSpec& g) { return std::cbrt(g.spacing(0) * g.spacing(1) * g.spacing(2)); }

// Trilinear value of a scalar grid field at p (clamped to the grid).
float trilinear(const field::GridSpec& g, const std::vector<float>& f, const float* p) {
  int i[3];
  float t[3];
  for (int k = 0; k < 3; ++k) {
    const float u = std::clamp((p[k] - g.lo[k]) / g.spacing(k), 0.f, float(g.n[k] - 1));
    i[k] = std::min(static_cast<int>(u), g.n[k] - 2);
    t[k] = u - static_cast<float>(i[k]);
  }
  float acc = 0.f;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const float w = (dx ? t[0] : 1 - t[0]) * (dy ? t[1] : 1 - t[1]) * (dz ? t[2] : 1 - t[2]);
    acc += w * f[g.index(i[0] + dx, i[1] + dy, i[2] + dz)];
  }
  return acc;
}

body::TriMesh run(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg, PoissonBackend& be,
                  PoissonReport* report) {
  const double t0 = now_seconds();
  int levels = 1;
  const field::GridSpec fine = poisson_fine_grid(xyz, normals, n, cfg, &levels);
  const std::vector<field::GridSpec> grids = poisson_grids(fine, levels);
  PoissonReport rep;
  // Runs f and adds its time (device work included when profiling) to acc.
  auto timed = [&](double& acc, auto&& f) {
    const double t = now_seconds();
    f();
    if (cfg.profile) be.wait();
    acc += now_seconds() - t;
  };
  std::vector<SplatEntries> sorts;
  timed(rep.seconds_sort, [&] {
    for (const auto& g : grids) sorts.push_back(splat_entries(g, xyz, normals, n));
  });
  // Area per sample: occupied cells * h^2 / 1.5 (a plane crosses 1.5 cells per h^2 on average over
  // orientations), on the finest grid whose occupied cells hold 2 samples or more on average.
  {
    size_t l = 0;
    for (size_t k = 0; k < grids.size(); ++k)
      if (static_cast<double>(n) >= 2.0 * sorts[k].occupied) l = k;
    const float h = level_h(grids[l]);
    rep.sample_area = static_cast<float>(sorts[l].occupied * double(h) * h / 1.5 / double(n));
  }
  std::vector<float> density;
  timed(rep.seconds_inputs, [&] {
    for (size_t l = 0; l < grids.size(); ++l) {
      const float h = level_h(grids[l]);
      be.setup(static_cast<int>(l), grids[l], sorts[l], xyz, normals, n, kBoxLap * rep.sample_area / h,
               kBoxLap * cfg.screening * rep.sample_area / h,
               l + 1 == grids.size() && cfg.trim > 0.f ? &density : nullptr);
    }
  });
  rep.levels.resize(grids.size());
  for (size_t l = 0; l < grids.size(); ++l) rep.levels[l].grid = grids[l];
  auto relax = [&](int l, int passes) {
    timed(rep.seconds_relax, [&] { be.relax(l, passes); });
    rep.levels[l].passes += passes;
  };
  // The coarsest grid: Jacobi passes until the change falls below the tolerance.
  auto coarse_solve = [&] {
    PoissonLevel& lv = rep.levels[0];
    for (int p = 1; p <= cfg.max_passes; ++p) {
      if (p % cfg.check_every != 0 && p != cfg.max_passes) {
        relax(0, 1);
        continue;
      }
      timed(rep.seconds_relax, [&] { lv.last_change = be.relax_checked(0); });
      ++lv.passes;
      if (lv.last_change < cfg.tolerance) break;
    }
  };
  // Coarse grids scale the equation by their h^2 (the box Laplacian is 1.008 h^2 lap).
  std::vector<float> scale(grids.size(), 1.f);
  for (size_t l = 1; l < grids.size(); ++l) {
    const float r = level_h(grids[l - 1]) / level_h(grids[l]);
    scale[l] = r * r;
  }
  std::function<void(int)> vcycle = [&](int l) {
    if (l == 0) return coarse_solve();
    relax(l, cfg.smooth_passes);
    timed(rep.seconds_transfer, [&] { be.restrict_to_coarser(l, scale[l]); });
    vcycle(l - 1);
    timed(rep.seconds_transfer, [&] { be.prolong_from_coarser(l, true); });
    relax(l, cfg.smooth_passes);
  };
  auto relative_residual = [&](int l, double rhs) {
    double r = 0.0;
    timed(rep.seconds_transfer, [&] { r = be.residual_sq(l); });
    return static_cast<float>(rhs > 0.0 ? std::sqrt(r / rhs) : 0.0);
  };
  for (size_t l = 0; l < grids.size(); ++l) {
    const double tl = now_seconds();
    const int li = static_cast<int>(l);
    PoissonLevel& lv = rep.levels[l];
    double rhs = 0.0;
    timed(rep.seconds_transfer, [&] { rhs = be.rhs_sq(li); });
    if (l == 0) {
      coarse_solve();
    } else {  // full multigrid: start from the coarser level's solution, then V-cycles
      timed(rep.seconds_transfer, [&] { be.prolong_from_coarser(li, false); });
      for (int c = 0; c < cfg.max_cycles; ++c) {
        vcycle(li);
        ++lv.cycles;
        lv.residual = relative_residual(li, rhs);
        if (lv.residual <= cfg.residual_tolerance) break;
      }
    }
    if (l == 0) lv.residual = relative_residual(0, rhs);
    be.wait();
    lv.seconds = now_seconds() - tl;
  }
  std::vector<float> chi;
  timed(rep.seconds_read, [&] { chi = be.result(levels - 1); });
  rep.seconds_solve = now_seconds() - t0;
  const double t1 = now_seconds();
  body::TriMesh mesh;
  timed(rep.seconds_marching, [&] {
    double iso = 0.0;
    for (size_t i = 0; i < n; ++i) iso += trilinear(fine, chi, xyz + 3 * i);
    rep.iso = static_cast<float>(iso / static_cast<double>(n));
    body::ScalarGrid sg;
    sg.nx = fine.n[0];
    sg.ny = fine.n[1];
    sg.nz = fine.n[2];
    for (int k = 0; k < 3; ++k) sg.origin[k] = fine.lo[k];
    sg.h = fine.spacing(0);
    sg.values.resize(chi.size());
    for (size_t v = 0; v < chi.size(); ++v) sg.values[v] = chi[v] - rep.iso;
    // The border voxels must be outside for a closed surface; a margin of empty cells keeps them so.
    mesh = body::marching_cubes(sg);
  });
  if (cfg.trim > 0.f) {
    timed(rep.seconds_trim, [&] {
      std::vector<float> vd(mesh.num_vertices());
      for (int i = 0; i < mesh.num_vertices(); ++i) vd[i] = trilinear(fine, density, mesh.v.data() + 3 * i);
      rep.trimmed_faces = trim_by_density(mesh, vd, cfg.trim);
    });
  }
  rep.seconds_extract = now_seconds() - t1;
  rep.seconds = now_seconds() - t0;
  if (report) *report = std::move(rep);
  return mesh;
}

}  // namespace

int trim_by_density(body::TriMesh& m, const std::vector<float>& vertex_density, float trim) {
  if (m.num_faces() == 0 || trim <= 0.f) return 0;
  std::vector<float> sorted = vertex_density;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const float cut = trim * sorted[sorted.size() / 2];
  std::vector<int> f;
  for (int t = 0; t < m.num_faces(); ++t) {
    const int* q = m.f.data() + 3 * t;
    if (vertex_density[q[0]] >= cut && vertex_density[q[1]] >= cut && vertex_density[q[2]] >= cut)
      f.insert(f.end(), q, q + 3);
  }
  const int dropped = m.num_faces() - static_cast<int>(f.size() / 3);
  std::vector<int> remap(m.num_vertices(), -1);
  std::vector<float> v;
  for (int& i : f) {
    if (remap[i] < 0) {
      remap[i] = static_cast<int>(v.size() / 3);
      v.insert(v.end(), m.v.begin() + 3 * i, m.v.begin() + 3 * i + 3);
    }
    i = remap[i];
  }
  m.v = std::move(v);
  m.f = std::move(f);
  return dropped;
}

body::TriMesh poisson_reconstruct(Runtime& rt, const float* xyz, const float* normals, size_t n,
                                  const PoissonConfig& cfg, PoissonReport* report) {
  int levels = 1;
  poisson_fine_grid(xyz, normals, n, cfg, &levels);
  const std::unique_ptr<PoissonBackend> be = make_device_backend(rt, levels);
  return run(xyz, normals, n, cfg, *be, report);
}

body::TriMesh poisson_reconstruct_host(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                       PoissonReport* report) {
  int levels = 1;
  poisson_fine_grid(xyz, normals, n, cfg, &levels);
  const std::unique_ptr<PoissonBackend> be = make_host_backend(levels);
  return run(xyz, normals, n, cfg, *be, report);
}

}  // namespace skirt::mesh
