// diffusion.cpp: per-voxel closest-face search over the grid, rows along x in parallel; each row
// seeds a voxel's search with its neighbour's face, whose distance bounds the answer.
#include "field/diffusion.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "field/inside_mask.hpp"
#include "field/triangle_bvh.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace skirt::field {

void validate_body_for_field(const body::BodyModel& b) {
  const std::string who = "field: body '" + b.name + "'";
  require(b.num_vertices > 0 && b.num_joints > 0, ErrorCode::kInvalidSize, who + ": needs vertices and joints");
  require(b.vertices.size() == static_cast<size_t>(b.num_vertices) * 3, ErrorCode::kInvalidSize,
          who + ": vertices has " + std::to_string(b.vertices.size()) + " floats, expected V*3");
  require(b.weights.size() == static_cast<size_t>(b.num_vertices) * b.num_joints, ErrorCode::kInvalidSize,
          who + ": weights has " + std::to_string(b.weights.size()) + " floats, expected V*J");
  require(!b.faces.empty() && b.faces.size() % 3 == 0, ErrorCode::kInvalidSize, who + ": faces must be F*3, F > 0");
  for (float v : b.vertices) require(std::isfinite(v), ErrorCode::kInvalidValue, who + ": vertices: non-finite value");
  for (int v = 0; v < b.num_vertices; ++v) {
    float s = 0.f;
    for (int j = 0; j < b.num_joints; ++j) {
      const float w = b.weights[static_cast<size_t>(v) * b.num_joints + j];
      require(std::isfinite(w) && w >= 0.f, ErrorCode::kInvalidValue,
              who + ": weights: vertex " + std::to_string(v) + " has a negative or non-finite weight");
      s += w;
    }
    require(s > 0.f, ErrorCode::kInvalidValue,
            who + ": weights: vertex " + std::to_string(v) + " has all-zero weights");
  }
}

DiffusedField diffuse_weights(const body::BodyModel& body, const GridSpec& grid, ClosestSearch search, int threads) {
  grid.validate("diffuse_weights");
  validate_body_for_field(body);
  const TriangleBvh bvh(body.vertices, body.faces);  // also checks face indices
  const int nx = grid.n[0], ny = grid.n[1], nz = grid.n[2], J = body.num_joints;
  const size_t nvox = grid.voxels();
  DiffusedField out;
  out.grid = grid;
  out.num_joints = J;
  out.weights.assign(nvox * J, 0.f);
  out.distance.assign(nvox, 0.f);
  const int rows = ny * nz;
#ifndef _OPENMP
  (void)threads;
#else
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 8) num_threads(nthreads)
#endif
  for (int row = 0; row < rows; ++row) {
    const int y = row % ny, z = row / ny;
    int hint = -1;
    std::vector<float> wp(J);
    for (int x = 0; x < nx; ++x) {
      const float p[3] = {grid.coord(0, x), grid.coord(1, y), grid.coord(2, z)};
      const MeshHit h = search == ClosestSearch::kBvh ? bvh.closest(p, hint) : bvh.closest_brute_force(p);
      hint = h.face;
      const size_t v = grid.index(x, y, z);
      out.distance[v] = std::sqrt(h.dist2);
      const int* f = &body.faces[static_cast<size_t>(h.face) * 3];
      float sum = 0.f;
      for (int j = 0; j < J; ++j) {
        float s = 0.f;
        for (int c = 0; c < 3; ++c) s += h.bary[c] * body.weights[static_cast<size_t>(f[c]) * J + j];
        wp[j] = s;
        sum += s;
      }
      for (int j = 0; j < J; ++j) out.weights[static_cast<size_t>(j) * nvox + v] = wp[j] / sum;
    }
  }
  out.inside = inside_mask(body.vertices, body.faces, grid);
  return out;
}

}  // namespace skirt::field
