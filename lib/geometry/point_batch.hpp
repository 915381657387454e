// point_batch.hpp: the device layout every geometry routine reads and writes: a batch of point sets
// (one per frame) with per-frame counts, each frame padded to a common `pad` points.
//
// Layout of a C-channel field of a batch (points: C = 3 for xyz; normals, residuals: 3; LBS weights: J):
//   element (frame f, channel c, point i) is at float index  f*frame_stride + c*channel_stride + i,
//   kFrameMajor   ([frame][C][pad]):    frame_stride = C*pad, channel_stride = pad   (the default)
//   kChannelMajor ([C][frame][pad]):    frame_stride = pad,   channel_stride = frames*pad
//     (the point-MLP activation layout X[C][M] with M = frames*pad, so decoder outputs need no copy).
// Points i >= counts[f] are padding: never read, never written. Per-point scalars (weights, radii,
// nearest-neighbour results) are [frame][pad] (both layouts agree for C = 1).
// Gradient buffers have the same layout and stride as the field they differentiate.
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/buffer.hpp"

namespace skirt {

class Runtime;

namespace geometry {

enum class BatchLayout { kFrameMajor, kChannelMajor };

// Default padding of points per frame (the GEMM point padding, so batches feed the MLPs directly).
constexpr int kPointPad = 128;

struct PointBatch {
  int frames = 0;
  int pad = 0;  // points per frame slot, a multiple of kPointPad
  BatchLayout layout = BatchLayout::kFrameMajor;
  std::vector<int> counts;  // valid points per frame, 1..pad
  Buffer xyz;               // 3-channel field, frames*3*pad floats
  Buffer counts_dev;        // the counts on device, int32[frames]

  // Strides of a C-channel field in this batch's layout.
  unsigned frame_stride(int channels = 3) const;
  unsigned channel_stride(int channels = 3) const;
  size_t field_floats(int channels = 3) const { return static_cast<size_t>(frames) * channels * pad; }
  size_t total_points() const;
  int max_count() const;

  // A batch with room for `counts` points per frame (xyz zero-filled); pad = round_up(max count, multiple),
  // or `pad` when given (>= max count). Throws kInvalidSize for no frames or an empty frame.
  static PointBatch allocate(Runtime& rt, const std::vector<int>& counts, BatchLayout layout = BatchLayout::kFrameMajor,
                             int pad = 0);
  // Uploads host frames, each xyz interleaved [n][3] (size 3n). Throws kInvalidSize for an empty frame.
  static PointBatch upload(Runtime& rt, const std::vector<std::vector<float>>& frames_xyz,
                           BatchLayout layout = BatchLayout::kFrameMajor, int pad = 0);
  // The points back on the host, one interleaved [n][3] vector per frame.
  std::vector<std::vector<float>> download(Runtime& rt) const;
};

// Packs per-frame interleaved [n][C] arrays into a C-channel field of `batch`'s layout (padding zero).
std::vector<float> pack_field(const PointBatch& batch, const std::vector<std::vector<float>>& frames, int channels);
// Inverse of pack_field: per-frame interleaved [n][C] arrays.
std::vector<std::vector<float>> unpack_field(const PointBatch& batch, const std::vector<float>& field, int channels);
// Device versions: a new buffer holding the packed field, and a read back of one.
Buffer upload_field(Runtime& rt, const PointBatch& batch, const std::vector<std::vector<float>>& frames, int channels);
std::vector<std::vector<float>> download_field(Runtime& rt, const PointBatch& batch, const Buffer& field, int channels);

// Throws Error(kInvalidSize) naming `what` unless the batch has frames, every count is in 1..pad,
// pad is a multiple of 4 (float4 alignment of sorted copies) and the buffers have the right sizes.
void validate(const PointBatch& batch, const char* what);
// Throws Error(kInvalidSize) unless `field` holds a C-channel field of `batch`.
void validate_field(const PointBatch& batch, const Buffer& field, int channels, const char* what);
// Throws Error(kInvalidSize) unless a and b have the same frame count (and counts when same_counts).
void require_same_frames(const PointBatch& a, const PointBatch& b, bool same_counts, const char* what);

}  // namespace geometry
}  // namespace skirt
