// poisson.cpp: the coarse-to-fine schedule of the screened Poisson reconstruction (poisson.hpp), run by
// the device (splat and right-hand side from kernels/mesh_poisson.cl, relaxation by field::DeviceRelaxer)
// or by plain C++ (splat_host, poisson_rhs_host, field::relax_pass_host); then the iso-value, marching
// cubes and the optional density trim, shared by both.
#include "mesh/poisson.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <unordered_set>

#include "base/clock.hpp"
#include "base/error.hpp"
#include "field/field_query.hpp"
#include "field/smoother.hpp"
#include "field/smoother_device.hpp"
#include "mesh/poisson_device.hpp"
#include "runtime/runtime.hpp"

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

// One level's solve; returns chi. `splat` receives the level's splat when asked (the fine level's
// weight sums give the trim densities).
struct Backend {
  std::function<void(const field::GridSpec&, const CellSort&, float lap_scale, float screen,
                     const std::vector<float>& start, std::vector<float>* density)>
      begin;
  std::function<float(bool)> pass;
  std::function<std::vector<float>()> result;
};

body::TriMesh run(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg, Backend& be,
                  PoissonReport* report) {
  const double t0 = now_seconds();
  const field::GridSpec fine = poisson_fine_grid(xyz, normals, n, cfg);
  int levels = cfg.levels;
  if (levels == 0) {
    const int longest = *std::max_element(fine.n.begin(), fine.n.end());
    levels = 1;
    while (levels < 8 && (longest >> (levels - 1)) > 16) ++levels;
  }
  const std::vector<field::GridSpec> grids = field::smoother_grids(fine, levels);
  std::vector<CellSort> sorts;
  for (const auto& g : grids) sorts.push_back(sort_into_cells(g, xyz, normals, n));
  // Area per sample: occupied cells * h^2 / 1.5 (a plane crosses 1.5 cells per h^2 on average over
  // orientations), on the finest grid whose occupied cells hold 2 samples or more on average.
  PoissonReport rep;
  {
    size_t l = 0;
    for (size_t k = 0; k < grids.size(); ++k)
      if (static_cast<double>(n) >= 2.0 * sorts[k].occupied) l = k;
    const float h = level_h(grids[l]);
    rep.sample_area = static_cast<float>(sorts[l].occupied * double(h) * h / 1.5 / double(n));
  }
  std::vector<float> chi, density;
  for (size_t l = 0; l < grids.size(); ++l) {
    const double tl = now_seconds();
    const field::GridSpec& g = grids[l];
    const bool last = l + 1 == grids.size();
    const float h = level_h(g);
    const float lap_scale = kBoxLap * rep.sample_area / h;
    const float screen = kBoxLap * cfg.screening * rep.sample_area / h;
    std::vector<float> start =
        l == 0 ? std::vector<float>(g.voxels(), 0.f) : field::resample_field_host(grids[l - 1], 1, chi, g);
    be.begin(g, sorts[l], lap_scale, screen, start, last && cfg.trim > 0.f ? &density : nullptr);
    PoissonLevel lv;
    lv.grid = g;
    int cap = cfg.max_passes;
    if (cfg.fine_passes > 0) {
      const int up = static_cast<int>(std::min<size_t>(grids.size() - 1 - l, 20));
      cap = static_cast<int>(std::min<long long>(cap, static_cast<long long>(cfg.fine_passes) << up));
    }
    int p = 0;
    while (p < cap) {
      ++p;
      const bool check = p % cfg.check_every == 0 || p == cap;
      const float c = be.pass(check);
      if (check) lv.last_change = c;
      if (check && c < cfg.tolerance) break;
    }
    lv.passes = p;
    chi = be.result();
    lv.seconds = now_seconds() - tl;
    rep.levels.push_back(lv);
  }
  rep.seconds_solve = now_seconds() - t0;
  const double t1 = now_seconds();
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
  body::TriMesh mesh = body::marching_cubes(sg);
  if (cfg.trim > 0.f) {
    std::vector<float> vd(mesh.num_vertices());
    for (int i = 0; i < mesh.num_vertices(); ++i) vd[i] = trilinear(fine, density, mesh.v.data() + 3 * i);
    rep.trimmed_faces = trim_by_density(mesh, vd, cfg.trim);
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
  field::DeviceRelaxer relax(rt, 1);
  Backend be;
  be.begin = [&](const field::GridSpec& g, const CellSort& s, float lap_scale, float screen,
                 const std::vector<float>& start, std::vector<float>* density) {
    Buffer splat = splat_device_buffer(rt, g, s);
    Buffer anchor, keep;
    poisson_rhs_device(rt, g, splat, lap_scale, screen, anchor, keep);
    relax.begin_device(g, std::move(anchor), std::move(keep), start);
    if (density) {
      density->resize(g.voxels());
      splat.read(rt, density->data(), g.voxels() * sizeof(float), 3 * g.voxels() * sizeof(float));
    }
  };
  be.pass = [&](bool check) {
    if (check) return relax.pass();
    relax.relax_async();
    return -1.f;
  };
  be.result = [&]() { return relax.result(); };
  return run(xyz, normals, n, cfg, be, report);
}

body::TriMesh poisson_reconstruct_host(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                       PoissonReport* report) {
  field::GridSpec grid;
  std::vector<float> anchor, keep, chi, tmp;
  Backend be;
  be.begin = [&](const field::GridSpec& g, const CellSort& s, float lap_scale, float screen,
                 const std::vector<float>& start, std::vector<float>* density) {
    grid = g;
    const std::vector<float> splat = splat_host(g, s);
    poisson_rhs_host(g, splat, lap_scale, screen, anchor, keep);
    chi = start;
    if (density) density->assign(splat.begin() + 3 * g.voxels(), splat.end());
  };
  be.pass = [&](bool) {
    const float d = field::relax_pass_host(grid, 1, chi, anchor, keep, tmp);
    chi.swap(tmp);
    return d;
  };
  be.result = [&]() { return chi; };
  return run(xyz, normals, n, cfg, be, report);
}

}  // namespace skirt::mesh
