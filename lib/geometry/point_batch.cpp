// point_batch.cpp: allocation, upload/download and validation of batched point fields.
#include "geometry/point_batch.hpp"

#include <algorithm>
#include <string>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::geometry {

unsigned PointBatch::frame_stride(int channels) const {
  return layout == BatchLayout::kFrameMajor ? static_cast<unsigned>(channels * pad) : static_cast<unsigned>(pad);
}

unsigned PointBatch::channel_stride(int channels) const {
  return layout == BatchLayout::kFrameMajor ? static_cast<unsigned>(pad) : static_cast<unsigned>(frames * pad);
}

size_t PointBatch::total_points() const {
  size_t n = 0;
  for (int c : counts) n += static_cast<size_t>(c);
  return n;
}

int PointBatch::max_count() const { return counts.empty() ? 0 : *std::max_element(counts.begin(), counts.end()); }

namespace {

void check_counts(const std::vector<int>& counts, const char* what) {
  require(!counts.empty(), ErrorCode::kInvalidSize, std::string(what) + ": a batch needs at least one frame");
  for (size_t f = 0; f < counts.size(); ++f)
    require(counts[f] > 0, ErrorCode::kInvalidSize,
            std::string(what) + ": frame " + std::to_string(f) + " has " + std::to_string(counts[f]) +
                " points (empty frames are not allowed)");
}

}  // namespace

PointBatch PointBatch::allocate(Runtime& rt, const std::vector<int>& counts, BatchLayout layout, int pad) {
  check_counts(counts, "PointBatch::allocate");
  PointBatch b;
  b.frames = static_cast<int>(counts.size());
  b.layout = layout;
  b.counts = counts;
  const int need = static_cast<int>(round_up(static_cast<size_t>(b.max_count()), kPointPad));
  require(pad == 0 || (pad >= b.max_count() && pad % 4 == 0), ErrorCode::kInvalidSize,
          "PointBatch::allocate: pad " + std::to_string(pad) + " is below the largest frame (" +
              std::to_string(b.max_count()) + ") or not a multiple of 4");
  b.pad = pad == 0 ? need : pad;
  b.xyz = Buffer(rt, b.field_floats(3) * sizeof(float));
  b.xyz.fill(rt, 0.f);
  b.counts_dev = Buffer(rt, counts.size() * sizeof(int));
  b.counts_dev.write(rt, counts.data(), counts.size() * sizeof(int));
  return b;
}

PointBatch PointBatch::upload(Runtime& rt, const std::vector<std::vector<float>>& frames_xyz, BatchLayout layout,
                              int pad) {
  std::vector<int> counts;
  for (size_t f = 0; f < frames_xyz.size(); ++f) {
    require(frames_xyz[f].size() % 3 == 0, ErrorCode::kInvalidSize,
            "PointBatch::upload: frame " + std::to_string(f) + " has " + std::to_string(frames_xyz[f].size()) +
                " floats, not a multiple of 3");
    counts.push_back(static_cast<int>(frames_xyz[f].size() / 3));
  }
  check_counts(counts, "PointBatch::upload");
  PointBatch b = allocate(rt, counts, layout, pad);
  const std::vector<float> packed = pack_field(b, frames_xyz, 3);
  b.xyz.write(rt, packed.data(), packed.size() * sizeof(float));
  return b;
}

std::vector<std::vector<float>> PointBatch::download(Runtime& rt) const { return download_field(rt, *this, xyz, 3); }

std::vector<float> pack_field(const PointBatch& batch, const std::vector<std::vector<float>>& frames, int channels) {
  require(
      static_cast<int>(frames.size()) == batch.frames, ErrorCode::kInvalidSize,
      "pack_field: " + std::to_string(frames.size()) + " frames given, the batch has " + std::to_string(batch.frames));
  std::vector<float> out(batch.field_floats(channels), 0.f);
  const size_t fs = batch.frame_stride(channels), cs = batch.channel_stride(channels);
  for (int f = 0; f < batch.frames; ++f) {
    const size_t n = static_cast<size_t>(batch.counts[f]);
    require(frames[f].size() == n * channels, ErrorCode::kInvalidSize,
            "pack_field: frame " + std::to_string(f) + " has " + std::to_string(frames[f].size()) +
                " floats, expected " + std::to_string(n * channels));
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < channels; ++c) out[f * fs + c * cs + i] = frames[f][i * channels + c];
  }
  return out;
}

std::vector<std::vector<float>> unpack_field(const PointBatch& batch, const std::vector<float>& field, int channels) {
  require(field.size() >= batch.field_floats(channels), ErrorCode::kInvalidSize,
          "unpack_field: field too small for the batch");
  std::vector<std::vector<float>> out(batch.frames);
  const size_t fs = batch.frame_stride(channels), cs = batch.channel_stride(channels);
  for (int f = 0; f < batch.frames; ++f) {
    const size_t n = static_cast<size_t>(batch.counts[f]);
    out[f].resize(n * channels);
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < channels; ++c) out[f][i * channels + c] = field[f * fs + c * cs + i];
  }
  return out;
}

Buffer upload_field(Runtime& rt, const PointBatch& batch, const std::vector<std::vector<float>>& frames, int channels) {
  return Buffer::from(rt, pack_field(batch, frames, channels));
}

std::vector<std::vector<float>> download_field(Runtime& rt, const PointBatch& batch, const Buffer& field,
                                               int channels) {
  validate_field(batch, field, channels, "download_field");
  std::vector<float> host(batch.field_floats(channels));
  field.read(rt, host.data(), host.size() * sizeof(float));
  return unpack_field(batch, host, channels);
}

void validate(const PointBatch& batch, const char* what) {
  require(batch.frames > 0 && static_cast<int>(batch.counts.size()) == batch.frames, ErrorCode::kInvalidSize,
          std::string(what) + ": the batch has no frames or its counts do not match its frame count");
  require(batch.pad > 0 && batch.pad % 4 == 0, ErrorCode::kInvalidSize,
          std::string(what) + ": pad " + std::to_string(batch.pad) + " is not a positive multiple of 4");
  for (int f = 0; f < batch.frames; ++f)
    require(batch.counts[f] > 0 && batch.counts[f] <= batch.pad, ErrorCode::kInvalidSize,
            std::string(what) + ": frame " + std::to_string(f) + " has " + std::to_string(batch.counts[f]) +
                " points (need 1.." + std::to_string(batch.pad) + "; empty frames are not allowed)");
  require(batch.counts_dev.bytes() >= static_cast<size_t>(batch.frames) * sizeof(int), ErrorCode::kInvalidSize,
          std::string(what) + ": the device counts buffer is missing or too small");
  validate_field(batch, batch.xyz, 3, what);
}

void validate_field(const PointBatch& batch, const Buffer& field, int channels, const char* what) {
  require(field && field.bytes() >= batch.field_floats(channels) * sizeof(float), ErrorCode::kInvalidSize,
          std::string(what) + ": a " + std::to_string(channels) + "-channel field needs " +
              std::to_string(batch.field_floats(channels)) + " floats, the buffer holds " +
              std::to_string(field.bytes() / sizeof(float)));
}

void require_same_frames(const PointBatch& a, const PointBatch& b, bool same_counts, const char* what) {
  require(a.frames == b.frames, ErrorCode::kInvalidSize,
          std::string(what) + ": " + std::to_string(a.frames) + " frames against " + std::to_string(b.frames));
  if (same_counts)
    require(a.counts == b.counts && a.pad == b.pad, ErrorCode::kInvalidSize,
            std::string(what) + ": the two batches differ in per-frame counts or padding");
}

}  // namespace skirt::geometry
