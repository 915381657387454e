// poisson.hpp: meshes from oriented points by screened Poisson reconstruction (Kazhdan & Hoppe 2013) on
// a regular grid, on the device. The points' normals (outward) are splatted trilinearly into a vector
// field V on a grid fitted to the cloud; the indicator chi solves the screened Poisson equation
//   lap(chi) = div(V) + a * chi,   a = alpha * (sample density per voxel, in area per volume),
// the Euler-Lagrange equation of  int |grad chi - V|^2 + alpha * int_samples chi^2  (chi jumps by about 1
// across the surface: V is normalised by an estimate of the area each sample stands for). It is solved by
// the LBS field smoother's machinery (field/smoother_device.hpp: Jacobi relaxation of the 124-neighbour
// Laplacian, nested coarse-to-fine over field::smoother_grids, each level splatted on its own grid). The
// surface is chi = mean of chi at the samples, extracted by the body's marching cubes (closed and
// consistently oriented: the grid keeps a margin of empty cells), optionally trimmed by sample density.
#pragma once

#include <cstddef>
#include <vector>

#include "body/mesh_marching_cubes.hpp"
#include "field/field_grid.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::mesh {

struct PoissonConfig {
  float cell = 0.005f;      // fine grid spacing in the points' units (metres on a person) ...
  int resolution = 0;       // ... or, when > 0, the number of cells along the cloud's longest side
  float screening = 4.f;    // alpha (>= 0): how strongly the surface is held to the samples
  int margin = 6;           // empty cells around the cloud's bounding box on each side (>= 3)
  int levels = 0;           // grids in the coarse-to-fine chain; 0: until the coarsest is about 16 cells long
  float tolerance = 2e-4f;  // a level stops when no chi changed by more than this (chi jumps by ~1)
  int max_passes = 400;     // per level, at most
  // The finest level relaxes at most this many passes, each coarser one twice as many as the next finer
  // (capped by max_passes): nested iteration leaves only errors at the finest scales to the fine grid,
  // and a fine pass costs 8 coarser ones. 0 (default, what the tests check): max_passes everywhere.
  int fine_passes = 0;
  int check_every = 8;                  // measure the change every this many passes
  float trim = 0.f;                     // > 0: drop faces with a vertex whose density is below trim * the median's
  size_t max_voxels = size_t(1) << 27;  // refuse finer grids (memory) with a message
};

struct PoissonLevel {
  field::GridSpec grid;
  int passes = 0;
  float last_change = 0.f;
  double seconds = 0.0;
};

struct PoissonReport {
  std::vector<PoissonLevel> levels;  // coarsest first
  float iso = 0.f;                   // the level set extracted
  float sample_area = 0.f;           // area per sample used to normalise V
  double seconds_solve = 0.0, seconds_extract = 0.0, seconds = 0.0;
  int trimmed_faces = 0;
};

// Reconstructs a mesh from n points (xyz and unit normals interleaved by 3). Throws skirt::Error
// (kInvalidArgument; kInvalidValue for NaN/Inf) for fewer than 4 points, a missing normal array,
// non-finite values, zero normals, points that are all equal, or a grid over max_voxels; faces are counter-clockwise
// seen from outside.
body::TriMesh poisson_reconstruct(Runtime& rt, const float* xyz, const float* normals, size_t n,
                                  const PoissonConfig& cfg, PoissonReport* report = nullptr);

// The same schedule in plain C++ (host splat, host relaxation), for tests on small grids.
body::TriMesh poisson_reconstruct_host(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg,
                                       PoissonReport* report = nullptr);

// ---- building blocks (exposed for tests) ----------------------------------------------------------

// Checks the input (see poisson_reconstruct) and returns the fine grid (spacing equal on all axes).
field::GridSpec poisson_fine_grid(const float* xyz, const float* normals, size_t n, const PoissonConfig& cfg);

// Points sorted by the cell that holds them (6 floats each: position, normal), cell_start per cell + 1.
struct CellSort {
  std::vector<float> pts;
  std::vector<int> cell_start;
  int occupied = 0;  // cells holding at least one point
};
CellSort sort_into_cells(const field::GridSpec& g, const float* xyz, const float* normals, size_t n);

// Splat [4][voxels] (V x, y, z, weight sum), device and host.
std::vector<float> splat_device(Runtime& rt, const field::GridSpec& g, const CellSort& s);
std::vector<float> splat_host(const field::GridSpec& g, const CellSort& s);

// Relaxation inputs (unpadded [voxels]) from a splat, as kernels/mesh_poisson.cl's skirt_mesh_rhs.
void poisson_rhs_host(const field::GridSpec& g, const std::vector<float>& splat, float lap_scale, float screen,
                      std::vector<float>& anchor, std::vector<float>& keep);

// Drops faces touching a vertex of density below trim * the median vertex density, then unused vertices.
int trim_by_density(body::TriMesh& m, const std::vector<float>& vertex_density, float trim);

}  // namespace skirt::mesh
