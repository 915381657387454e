// poisson.hpp: meshes from oriented points by screened Poisson reconstruction (Kazhdan & Hoppe 2013) on
// a regular grid, on the device. The points' normals (outward) are splatted trilinearly into a vector
// field V on a grid fitted to the cloud; the indicator chi solves the screened Poisson equation
//   lap(chi) = div(V) + a * chi,   a = alpha * (sample density per voxel, in area per volume),
// the Euler-Lagrange equation of  int |grad chi - V|^2 + alpha * int_samples chi^2  (chi jumps by about 1
// across the surface: V is normalised by an estimate of the area each sample stands for). It is solved by
// full multigrid over a chain of nested grids (each halves the cells of the next finer, the fine grid's
// cell counts rounded up to make them nest), each level splatted on its own grid: the coarsest is relaxed
// to a tolerance, its solution interpolated to the next finer level, which then runs V-cycles (relaxation,
// full-weighting restriction of the residual, the correction solved on the coarser levels, trilinear
// prolongation, relaxation) until its residual norm falls below residual_tolerance times its right-hand
// side's, and so on up to the fine grid. The relaxation is the LBS field smoother's (field/smoother_device.hpp:
// Jacobi passes of the 124-neighbour Laplacian, on the device); the transfers are kernels/mesh_multigrid.cl.
// The surface is chi = mean of chi at the samples, extracted by the body's marching cubes (closed and
// consistently oriented: the grid keeps a margin of empty cells), optionally trimmed by sample density.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "body/mesh_marching_cubes.hpp"
#include "field/field_grid.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::mesh {

struct PoissonConfig {
  float cell = 0.004f;     // fine grid spacing in the points' units (metres on a person) ...
  int resolution = 0;      // ... or, when > 0, the number of cells along the cloud's longest side
  float screening = 64.f;  // alpha (>= 0): how strongly the surface is held to the samples
  int margin = 6;          // empty cells around the cloud's bounding box on each side (>= 3)
  int levels = 0;          // grids in the multigrid chain; 0: until the coarsest is about 16 cells long or 8 cells thin
  float residual_tolerance = 2e-3f;  // a level's V-cycles stop at |r| <= this * |b| (L2 norms over voxels)
  int max_cycles = 8;                // V-cycles per level, at most
  int smooth_passes = 2;             // relaxation passes before and after each coarse-grid correction
  float tolerance = 1e-5f;  // the coarsest grid relaxes until no chi changed by more than this (chi jumps by ~1) ...
  int max_passes = 400;     // ... or this many passes
  int check_every = 8;      // measure the change on the coarsest grid every this many passes
  float trim = 0.f;         // > 0: drop faces with a vertex whose density is below trim * the median's
  bool profile = false;     // wait for the device after every step, so the report's per-phase times are exact
  size_t max_voxels = size_t(1) << 27;  // refuse finer grids (memory) with a message
};

struct PoissonLevel {
  field::GridSpec grid;
  int passes = 0;           // relaxation passes on this grid, in all cycles
  int cycles = 0;           // V-cycles run with this grid as the finest (0 on the coarsest)
  float residual = 0.f;     // |r| / |b| when its cycles stopped (the coarsest: after its solve)
  float last_change = 0.f;  // the coarsest grid: the largest change of its last checked pass
  double seconds = 0.0;     // its stage (interpolation and cycles), device work included
};

struct PoissonReport {
  std::vector<PoissonLevel> levels;  // coarsest first
  float iso = 0.f;                   // the level set extracted
  float sample_area = 0.f;           // area per sample used to normalise V
  double seconds_solve = 0.0, seconds_extract = 0.0, seconds = 0.0;
  // Phases (with profile, device work is waited for in each): each grid's splat entries on the host,
  // the splat's scatter and right-hand side of every level on the device, relaxation passes, residuals and transfers
  // between levels (restriction, prolongation, norms), reading chi back, iso-value and marching cubes, trim.
  double seconds_sort = 0.0, seconds_inputs = 0.0, seconds_relax = 0.0, seconds_transfer = 0.0, seconds_read = 0.0,
         seconds_marching = 0.0, seconds_trim = 0.0;
  int trimmed_faces = 0;
};

// Reconstructs a mesh from n points (xyz and unit normals interleaved by 3). Throws skirt::Error
// (kInvalidArgument; kInvalidValue for NaN/Inf) for fewer than 4 points, a missing normal array,
// non-finite values, zero normals, points that are all equal, or a grid over max_voxels; faces are counter-clockwise
// seen from outside.
body::TriMesh poisson_reconstruct(Runtime& rt, const float* xyz, const float* normals, size_t n,
                                  const PoissonConfig& cfg, PoissonReport* report = nullptr);

// The same schedule in plain C++ (host splat, relaxation and transfers), for tests on small grids.
body::TriMesh poisson_reconstruct_host(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                       PoissonReport* report = nullptr);

// ---- building blocks (exposed for tests) ----------------------------------------------------------

// Checks the input (see poisson_reconstruct) and returns the fine grid (spacing equal on all axes, cell
// counts multiples of 2^(levels - 1)); *levels receives the number of levels (cfg.levels or the default).
field::GridSpec poisson_fine_grid(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                  int* levels = nullptr);

// The nested chain from the fine grid, coarsest first: each level has (n - 1) / 2 cells per axis of the
// next finer one and the same bounds (the fine cell counts must be multiples of 2^(levels - 1)).
std::vector<field::GridSpec> poisson_grids(const field::GridSpec& fine, int levels);

// The splat's non-zero voxels: ascending voxel indices and, 4 floats each, sum of w * unit normal (x, y,
// z) and sum of w over the points whose trilinear weight w at the voxel is not 0 (summed in point order).
struct SplatEntries {
  std::vector<uint32_t> voxel;
  std::vector<float> value;
  int occupied = 0;  // cells holding at least one point
};
SplatEntries splat_entries(const field::GridSpec& g, const float* xyz, const float* normals, size_t n);

// Splat [4][voxels] (V x, y, z, weight sum): the device's from the entries, the dense host reference
// straight from the points.
std::vector<float> splat_device(Runtime& rt, const field::GridSpec& g, const SplatEntries& e);
std::vector<float> splat_host(const field::GridSpec& g, const float* xyz, const float* normals, size_t n);

// Relaxation inputs (unpadded [voxels]) from a splat, as kernels/mesh_poisson.cl's skirt_mesh_rhs.
void poisson_rhs_host(const field::GridSpec& g, const std::vector<float>& splat, float lap_scale, float screen,
                      std::vector<float>& anchor, std::vector<float>& keep);

// Multigrid transfers (kernels/mesh_multigrid.cl's references; fields unpadded [voxels], grids nested):
// the residual r = upd / keep_f restricted by full weighting, times scale, into the coarse anchor
// keep_c * scale * R(r); and the trilinear prolongation chi_f = (add ? chi_f : 0) + P(e_c).
std::vector<float> restrict_residual_host(const field::GridSpec& fine, const std::vector<float>& upd,
                                          const std::vector<float>& keep_f, const field::GridSpec& coarse,
                                          const std::vector<float>& keep_c, float scale);
void prolong_host(const field::GridSpec& coarse, const std::vector<float>& e_c, const field::GridSpec& fine,
                  std::vector<float>& chi_f, bool add);

// Drops faces touching a vertex of density below trim * the median vertex density, then unused vertices.
int trim_by_density(body::TriMesh& m, const std::vector<float>& vertex_density, float trim);

}  // namespace skirt::mesh
