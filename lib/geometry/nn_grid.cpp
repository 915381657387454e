// nn_grid.cpp: host side of the device uniform grid (kernels/knn_grid.cl) and the brute-force
// nearest neighbour (kernels/knn_brute.cl).
#include "geometry/nn_grid.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::geometry {

namespace {

constexpr size_t kWg = 128;     // KNN_WG in knn_grid.cl; pads are multiples of 4, so groups may run over
constexpr size_t kChunk = 256;  // KNN_CHUNK in knn_grid.cl
constexpr size_t kQueryWg = 64;
constexpr size_t kRowSlack = 16;  // sorted rows are read 8 at a time past a segment's end
const char* kDefines1 = "-DKNN_K=1";

}  // namespace

void ensure_bytes(Runtime& rt, Buffer& b, size_t bytes) {
  if (!b || b.bytes() < bytes) b = Buffer(rt, bytes);
}

void PointGrid::build(Runtime& rt, const PointBatch& points, const GridOptions& options) {
  validate(points, "PointGrid::build");
  require(std::isfinite(options.cells_per_point) && options.cells_per_point > 0.f, ErrorCode::kInvalidArgument,
          "PointGrid::build: cells_per_point must be a positive number");
  frames_ = points.frames;
  pad_ = points.pad;
  counts_ = points.counts;
  ensure_bytes(rt, counts_dev_, frames_ * sizeof(int));
  cl_check(clEnqueueCopyBuffer(rt.queue(), points.counts_dev.mem(), counts_dev_.mem(), 0, 0, frames_ * sizeof(int), 0,
                               nullptr, nullptr),
           "clEnqueueCopyBuffer(grid counts)");
  const size_t frames = static_cast<size_t>(frames_), pad = static_cast<size_t>(pad_);
  ccap_ = static_cast<unsigned>(round_up(static_cast<size_t>(std::ceil(options.cells_per_point * pad)) + 1, kChunk));
  nblocks_ = static_cast<unsigned>(div_up(ccap_, kChunk));
  bbox_groups_ = static_cast<unsigned>(div_up(pad, kWg));

  ensure_bytes(rt, bbox_partial_, frames * bbox_groups_ * 6 * sizeof(float));
  ensure_bytes(rt, params_, frames * 8 * sizeof(float));
  ensure_bytes(rt, cell_of_, frames * pad * sizeof(int));
  ensure_bytes(rt, cell_count_, frames * ccap_ * sizeof(int));
  ensure_bytes(rt, cell_start_, frames * (ccap_ + 1) * sizeof(int));
  ensure_bytes(rt, block_sum_, frames * nblocks_ * sizeof(int));
  spad_ = static_cast<unsigned>(pad + kRowSlack);
  ensure_bytes(rt, sorted_xyz_, frames * spad_ * 3 * sizeof(float));
  ensure_bytes(rt, sorted_id_, frames * pad * sizeof(int));

  const cl_uint fs = points.frame_stride(3), cs = points.channel_stride(3), upad = static_cast<cl_uint>(pad);
  // Bounding boxes and grid parameters.
  cl_kernel k = rt.kernel("knn_grid", "skirt_knn_bbox_partial", kDefines1);
  set_args(k, points.xyz, fs, cs, points.counts_dev, bbox_partial_, LocalMem{6 * kWg * sizeof(float)});
  launch2d(rt, k, bbox_groups_ * kWg, frames, kWg, 1);
  k = rt.kernel("knn_grid", "skirt_knn_grid_params", kDefines1);
  set_args(k, bbox_partial_, static_cast<cl_uint>(bbox_groups_), points.counts_dev, static_cast<cl_uint>(ccap_),
           static_cast<cl_float>(options.cells_per_point), params_, LocalMem{6 * kWg * sizeof(float)});
  launch2d(rt, k, kWg, frames, kWg, 1);
  // Counting sort by cell.
  cell_count_.fill(rt, 0.f, frames * ccap_ * sizeof(int));
  k = rt.kernel("knn_grid", "skirt_knn_cell_count", kDefines1);
  set_args(k, points.xyz, fs, cs, points.counts_dev, upad, params_, static_cast<cl_uint>(ccap_), cell_of_, cell_count_);
  launch2d(rt, k, pad, frames, kQueryWg, 1);
  k = rt.kernel("knn_grid", "skirt_knn_scan_blocks", kDefines1);
  set_args(k, cell_count_, static_cast<cl_uint>(ccap_), static_cast<cl_uint>(nblocks_), block_sum_);
  launch2d(rt, k, nblocks_, frames, 16, 1);
  k = rt.kernel("knn_grid", "skirt_knn_scan_apply", kDefines1);
  set_args(k, cell_count_, static_cast<cl_uint>(ccap_), static_cast<cl_uint>(nblocks_), block_sum_, cell_start_);
  launch2d(rt, k, nblocks_, frames, 16, 1);
  k = rt.kernel("knn_grid", "skirt_knn_scatter", kDefines1);
  set_args(k, points.counts_dev, upad, cell_of_, cell_count_, static_cast<cl_uint>(ccap_), sorted_id_);
  launch2d(rt, k, pad, frames, kQueryWg, 1);
  k = rt.kernel("knn_grid", "skirt_knn_cell_sort", kDefines1);
  set_args(k, points.xyz, fs, cs, upad, params_, cell_start_, static_cast<cl_uint>(ccap_), sorted_id_, sorted_xyz_,
           static_cast<cl_uint>(spad_));
  launch2d(rt, k, ccap_, frames, kQueryWg, 1);
}

void PointGrid::check_built(const char* what) const {
  require(frames_ > 0, ErrorCode::kInvalidArgument, std::string(what) + ": the grid has not been built");
}

void PointGrid::check_queries(const PointBatch& queries, const char* what) const {
  check_built(what);
  validate(queries, what);
  require(queries.frames == frames_, ErrorCode::kInvalidSize,
          std::string(what) + ": " + std::to_string(queries.frames) + " query frames against a grid of " +
              std::to_string(frames_));
}

void PointGrid::nearest(Runtime& rt, const PointBatch& queries, Buffer& idx, Buffer& d2) const {
  check_queries(queries, "PointGrid::nearest");
  const size_t n = static_cast<size_t>(frames_) * queries.pad;
  ensure_bytes(rt, idx, n * sizeof(int));
  ensure_bytes(rt, d2, n * sizeof(float));
  cl_kernel k = rt.kernel("knn_grid", "skirt_knn_query", kDefines1);
  set_args(k, queries.xyz, queries.frame_stride(3), queries.channel_stride(3), queries.counts_dev, params_, cell_start_,
           static_cast<cl_uint>(ccap_), sorted_xyz_, static_cast<cl_uint>(spad_), sorted_id_,
           static_cast<cl_uint>(pad_), idx, d2, static_cast<cl_uint>(queries.pad));
  launch2d(rt, k, queries.pad, frames_, kQueryWg, 1);
}

void PointGrid::nearest(Runtime& rt, const PointGrid& queries, Buffer& idx, Buffer& d2) const {
  check_built("PointGrid::nearest(grid)");
  queries.check_built("PointGrid::nearest(grid): queries");
  require(queries.frames_ == frames_, ErrorCode::kInvalidSize,
          "PointGrid::nearest(grid): " + std::to_string(queries.frames_) + " query frames against a grid of " +
              std::to_string(frames_));
  const size_t n = static_cast<size_t>(frames_) * queries.pad_;
  ensure_bytes(rt, idx, n * sizeof(int));
  ensure_bytes(rt, d2, n * sizeof(float));
  cl_kernel k = rt.kernel("knn_grid", "skirt_knn_query_sorted", kDefines1);
  set_args(k, queries.sorted_xyz_, static_cast<cl_uint>(queries.spad_), queries.sorted_id_,
           static_cast<cl_uint>(queries.pad_), queries.counts_dev_, params_, cell_start_, static_cast<cl_uint>(ccap_),
           sorted_xyz_, static_cast<cl_uint>(spad_), sorted_id_, static_cast<cl_uint>(pad_), idx, d2,
           static_cast<cl_uint>(queries.pad_));
  launch2d(rt, k, queries.pad_, frames_, kQueryWg, 1);
}

void PointGrid::check_k(int k, const char* what) const {
  require(k >= 2 && k <= 8, ErrorCode::kInvalidArgument,
          std::string(what) + ": k must be in 2..8, got " + std::to_string(k));
  for (int f = 0; f < frames_; ++f)
    require(counts_[f] >= k, ErrorCode::kInvalidSize,
            std::string(what) + ": frame " + std::to_string(f) + " has " + std::to_string(counts_[f]) +
                " points, fewer than k = " + std::to_string(k));
}

double RadiusStats::std() const {
  return n > 1 ? std::sqrt(std::max(0.0, (sq - sum * sum / double(n)) / double(n - 1))) : 0.0;
}

void PointGrid::add_radius_stats(Runtime& rt, const PointBatch& points, int frames, Buffer& radius,
                                 RadiusStats& stats) const {
  knn_radius(rt, points, radius);
  const auto rv = radius.to_vector(rt);
  for (int f = 0; f < frames; ++f)
    for (int i = 0; i < points.counts[f]; ++i) {
      const double r = rv[static_cast<size_t>(f) * points.pad + i];
      stats.sum += r, stats.sq += r * r, ++stats.n;
    }
}

void PointGrid::knn_radius(Runtime& rt, const PointBatch& queries, Buffer& radius, int k) const {
  check_queries(queries, "PointGrid::knn_radius");
  check_k(k, "PointGrid::knn_radius");
  ensure_bytes(rt, radius, static_cast<size_t>(frames_) * queries.pad * sizeof(float));
  cl_kernel kr = rt.kernel("knn_grid", "skirt_knn_radius", "-DKNN_K=" + std::to_string(k));
  set_args(kr, queries.xyz, queries.frame_stride(3), queries.channel_stride(3), queries.counts_dev, params_,
           cell_start_, static_cast<cl_uint>(ccap_), sorted_xyz_, static_cast<cl_uint>(spad_), radius,
           static_cast<cl_uint>(queries.pad));
  launch2d(rt, kr, queries.pad, frames_, kQueryWg, 1);
}

void PointGrid::knn_radius_self(Runtime& rt, Buffer& radius, int k) const {
  check_built("PointGrid::knn_radius_self");
  check_k(k, "PointGrid::knn_radius_self");
  ensure_bytes(rt, radius, static_cast<size_t>(frames_) * pad_ * sizeof(float));
  cl_kernel kr = rt.kernel("knn_grid", "skirt_knn_radius_self", "-DKNN_K=" + std::to_string(k));
  set_args(kr, counts_dev_, params_, cell_start_, static_cast<cl_uint>(ccap_), sorted_xyz_, static_cast<cl_uint>(spad_),
           sorted_id_, static_cast<cl_uint>(pad_), radius, static_cast<cl_uint>(pad_));
  launch2d(rt, kr, pad_, frames_, kQueryWg, 1);
}

void nearest_brute(Runtime& rt, const PointBatch& queries, const PointBatch& targets, Buffer& idx, Buffer& d2) {
  validate(queries, "nearest_brute: queries");
  validate(targets, "nearest_brute: targets");
  require_same_frames(queries, targets, false, "nearest_brute");
  const size_t n = static_cast<size_t>(queries.frames) * queries.pad;
  ensure_bytes(rt, idx, n * sizeof(int));
  ensure_bytes(rt, d2, n * sizeof(float));
  cl_kernel k = rt.kernel("knn_brute", "skirt_knn_brute");
  set_args(k, queries.xyz, queries.frame_stride(3), queries.channel_stride(3), queries.counts_dev, targets.xyz,
           targets.frame_stride(3), targets.channel_stride(3), targets.counts_dev, idx, d2,
           static_cast<cl_uint>(queries.pad));
  launch2d(rt, k, queries.pad, queries.frames, kQueryWg, 1);
}

}  // namespace skirt::geometry
