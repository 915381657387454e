// smoother.hpp: lowers the paper's Laplacian energy of a diffused LBS field (method.md §5 step 3).
//
// The paper's energy: E(W) = mean over voxels v of || Lap(W)_v ||_2 over joints, with
// Lap(W)_v = W_v - (mean of the other 124 taps of the 5x5x5 neighbourhood, replicate padding), and
// W = normalise(clamp(W_nn + Delta, 0, 1)). The reference lowers it by 3,001 Adam steps on Delta and
// stops there: E alone is minimised by a constant field, so only early stopping keeps the body in it.
//
// What we solve instead, exactly: the linear system, for every voxel v and joint j,
//   (1 - beta_v) Lap(W)_vj + beta_v (W_vj - W_nn,vj) = 0,
// with beta_v = 1 for voxels inside the body (and, optionally, within anchor_distance of its surface),
// which pins them to W_nn, and beta_v = fidelity elsewhere. In the interior of the grid (where Lap is
// symmetric) this minimises 1/2 sum W.Lap(W) + 1/2 sum g_v ||W_v - W_nn,v||^2 with g = beta / (1 - beta):
// a screened-Poisson smoothing of the nearest-surface field. Where W_nn is already smooth the field keeps
// it; across its jumps (between the legs, under the arms) it blends over a length of about
// h * sqrt(1.008 (1 - beta) / beta) (h the spacing; 4.8 cm for beta = 0.1 on the reference grid; 1.008 h^2
// is half the per-axis variance of the 124 taps). Border rows keep the paper's replicate padding.
// We solve it by Jacobi relaxation,
//   W_v <- normalise(clamp((1 - beta_v) mean124(W)_v + beta_v W_nn,v)),
// which is W = normalise(clamp(W_nn + Delta)) with Delta updated by a relaxation step. Each pass is a
// convex combination of simplex points, so weights stay non-negative and sum to 1. The mean uses the
// separable 5x5x5 box sum (kernels/field_smooth.cl: in-plane 5x5 sums, then 5-plane sums fused with the
// update), so a pass costs 30 taps per voxel instead of 125. Nested iteration (coarse-to-fine) supplies the
// smooth part of the solution: each coarser grid halves the resolution (with g scaled by 4 per level,
// so the blending length stays the same in metres), is relaxed to the tolerance, and is interpolated
// trilinearly as the next finer grid's start.
#pragma once

#include <utility>
#include <vector>

#include "field/diffusion.hpp"
#include "field/field_grid.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::field {

struct SmootherConfig {
  int levels = 3;               // grids in the coarse-to-fine chain (1 = the fine grid only)
  bool anchor_inside = true;    // pin the voxels inside the body (needs a closed mesh)
  float anchor_distance = 0.f;  // metres (>= 0); also pin outside voxels at most this far from the surface
  float fidelity = 0.1f;        // beta of the other voxels, in [0, 1): smaller blends over longer distances
  float tolerance = 1e-4f;      // a level stops when no weight changed by more than this in one (checked) pass
  int check_every = 4;          // measure the change every this many passes (it costs a reduction)
  int max_passes = 500;         // per level
  int energy_every = 0;         // record the paper's energy every this many passes (0: first and last per level)
  int project_every = 32;       // renormalise (clamp + L1) every this many passes, and after the last
};

struct SmootherLevel {
  GridSpec grid;
  int passes = 0;
  float last_change = 0.f;                     // largest weight change in the last checked pass
  std::vector<std::pair<int, double>> energy;  // (pass, paper energy) on this level's grid
  double seconds = 0.0;
};

struct SmootherReport {
  std::vector<SmootherLevel> levels;  // coarsest first; the last is the fine grid
  double energy_before = 0.0;         // paper energy of W_nn on the fine grid
  double energy_after = 0.0;          // paper energy of the result
  double seconds = 0.0;
};

// Device smoother: returns the smoothed field [J][nz][ny][nx].
std::vector<float> smooth_field(Runtime& rt, const DiffusedField& nn, const SmootherConfig& cfg,
                                SmootherReport* report = nullptr);

// Plain C++ version of the same schedule (dense 125-tap loops), for tests on small grids.
std::vector<float> smooth_field_host(const DiffusedField& nn, const SmootherConfig& cfg,
                                     SmootherReport* report = nullptr);

// Plain C++ building blocks (dense, replicate padding), also used by the tests.
// One pass W' = keep * mean124(W) + anchor; returns the largest |W' - W|.
float relax_pass_host(const GridSpec& g, int J, const std::vector<float>& w, const std::vector<float>& anchor,
                      const std::vector<float>& keep, std::vector<float>& out);
void project_host(const GridSpec& g, int J, std::vector<float>& w);
std::vector<float> laplacian_host(const GridSpec& g, int J, const std::vector<float>& w);
double laplacian_energy_host(const GridSpec& g, int J, const std::vector<float>& w);

// The paper's energy on the device (separable box sums).
double laplacian_energy_device(Runtime& rt, const GridSpec& g, int J, const std::vector<float>& w);

// The chain of grids the smoother uses, coarsest first (each axis (n + 1) / 2, at least 4).
std::vector<GridSpec> smoother_grids(const GridSpec& fine, int levels);

}  // namespace skirt::field
