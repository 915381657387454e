// nn_grid.hpp: exact nearest neighbours on device with a uniform grid per frame, built on device
// (bounding box, counting sort by cell) and searched in growing rings of cells until the best
// distance is bounded. Everything is enqueued on the runtime's queue; nothing is read back, so a
// training step can build, query and feed the losses without a host sync.
//
// Results are [frame][queries.pad]: int32 index of the nearest point within the target frame and
// its float squared distance (what chamferdist returns). The distance is exact; among points at
// exactly the same distance the first in (cell, index) order wins among the visited cells, so results
// are deterministic.
// The search is O(points per cell) for well-spread sets; sets with most points in one cell (a tight
// cluster plus a far outlier) degrade towards brute force but stay exact.
#pragma once

#include <cstddef>
#include <vector>

#include "geometry/point_batch.hpp"
#include "runtime/buffer.hpp"

namespace skirt {

class Runtime;

namespace geometry {

struct GridOptions {
  // Cells per point over the frame's bounding box (axes thinner than a cell get one cell). Measured on
  // PoCL (bench_geometry, body-like surfaces): K = 1 is fastest at 0.25-0.5 (the 8-wide scan makes
  // candidates cheap, cells and rings dear), K = 5 radii at 1-3.
  float cells_per_point = 0.5f;
};

// Running sums of kNN radii: their mean and sample standard deviation.
struct RadiusStats {
  double sum = 0, sq = 0;
  size_t n = 0;
  double mean() const { return n ? sum / double(n) : 0.0; }
  double std() const;
};

class PointGrid {
 public:
  PointGrid() = default;

  // Builds the grids of every frame of `points` (validated: kInvalidSize for empty frames). Buffers are
  // reused between builds of same-sized batches. The grid keeps its own sorted copy of the points.
  void build(Runtime& rt, const PointBatch& points, const GridOptions& options = {});

  // Nearest grid point (same frame) of every query point. idx and d2 are (re)allocated to
  // frames * queries.pad entries when too small. Throws kInvalidSize if frame counts differ.
  void nearest(Runtime& rt, const PointBatch& queries, Buffer& idx, Buffer& d2) const;

  // The same for the points of another grid built over the queries (e.g. both grids of a Chamfer
  // step): queries run in that grid's cell order, which keeps memory access coherent. Results are
  // indexed by the queries' original point order, as nearest() gives them.
  void nearest(Runtime& rt, const PointGrid& queries, Buffer& idx, Buffer& d2) const;

  // SkiRT's kNN radius (the reference's knn_points with K = 5, self included: the mean distance to the 4
  // nearest other points), for the adaptive weights, the upsampling and the avatar's radius statistics.
  static constexpr int kRadiusK = 5;

  // Mean Euclidean distance from each query to its neighbours 1..k-1 among its k nearest grid points
  // (self included when the queries are the grid's own points: pytorch3d knn_points with K = k).
  // radius is [frames][queries.pad]; 2 <= k <= 8. Throws kInvalidSize when a frame has fewer than k points.
  void knn_radius(Runtime& rt, const PointBatch& queries, Buffer& radius, int k = kRadiusK) const;

  // knn_radius of the grid's own points (the adaptive weights' case), visited in cell order;
  // radius is [frames][pad] in the built batch's point order.
  void knn_radius_self(Runtime& rt, Buffer& radius, int k = kRadiusK) const;

  // Adds the kNN radius of every point of frames [0, frames) of the batch the grid was built over
  // (`points`) to `stats`: the avatar's point-uniformity figures. Recomputes `radius` (scratch).
  void add_radius_stats(Runtime& rt, const PointBatch& points, int frames, Buffer& radius, RadiusStats& stats) const;

  int frames() const { return frames_; }
  int pad() const { return pad_; }
  unsigned cell_capacity() const { return ccap_; }
  // Grid parameters per frame (8 floats: origin xyz, h, 1/h, nx, ny, nz), for tests and diagnostics.
  const Buffer& params() const { return params_; }

 private:
  void check_queries(const PointBatch& queries, const char* what) const;
  void check_built(const char* what) const;
  void check_k(int k, const char* what) const;

  int frames_ = 0, pad_ = 0;
  std::vector<int> counts_;
  Buffer counts_dev_;  // copy of the built batch's device counts
  unsigned ccap_ = 0, nblocks_ = 0, bbox_groups_ = 0, spad_ = 0;
  Buffer bbox_partial_, params_, cell_of_, cell_count_, cell_start_, block_sum_, sorted_xyz_, sorted_id_;
};

// Brute force on device (SoA float16 loads): same results as PointGrid::nearest, O(M*N).
void nearest_brute(Runtime& rt, const PointBatch& queries, const PointBatch& targets, Buffer& idx, Buffer& d2);

// Makes sure b holds at least `bytes` bytes (reallocates, contents lost, when smaller).
void ensure_bytes(Runtime& rt, Buffer& b, size_t bytes);

}  // namespace geometry
}  // namespace skirt
