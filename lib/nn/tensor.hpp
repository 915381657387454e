// tensor.hpp: device tensors for the nn room. Point features are channel-first, PointTensor
// [c][ld]: a batch of B frames of N points is merged into n = B*N consecutive columns and the total
// is padded to ld = round_up(n, kGemmPointPad) (one pad at the end, not per frame). Invariant: padding
// columns hold zeros in every activation and gradient; kernels only write columns < n.
// Maps are NCHW, MapTensor [b][c][h][w]. Views (PointView, MapView) address a block of rows or
// channels inside a bigger buffer, which makes channel concatenation zero-copy.
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/buffer.hpp"
#include "runtime/gemm.hpp"
#include "runtime/launch.hpp"

namespace skirt::nn {

// Rows [off/ld ...] of a channel-first point buffer: element (r, j) at mem[off + r*ld + j].
struct PointView {
  cl_mem mem = nullptr;
  size_t off = 0, c = 0, n = 0, ld = 0;
  // Rows [r0, r0 + count) of this view.
  PointView rows(size_t r0, size_t count) const;
};

// Channels of an NCHW map: element (b, ch, y, x) at mem[off + b*bs + (ch*h + y)*w + x].
struct MapView {
  cl_mem mem = nullptr;
  size_t off = 0, b = 0, c = 0, h = 0, w = 0, bs = 0;
  size_t hw() const { return h * w; }
  // Channels [c0, c0 + count) of this view.
  MapView channels(size_t c0, size_t count) const;
};

inline size_t pad_points(size_t n) { return round_up(n, kGemmPointPad); }
inline size_t pad_channels(size_t c) { return (c + 15) / 16 * 16; }

// An owned, zero-filled channel-first point tensor.
struct PointTensor {
  Buffer buf;
  size_t c = 0, n = 0, ld = 0;
  PointTensor() = default;
  PointTensor(Runtime& rt, size_t channels, size_t points);
  PointView view() const { return {buf.mem(), 0, c, n, ld}; }
  PointView rows(size_t r0, size_t count) const { return view().rows(r0, count); }
  // Host copies of the valid columns, row-major [c][n].
  std::vector<float> download(Runtime& rt) const;
  void upload(Runtime& rt, const std::vector<float>& rows_by_n);
};

// An owned, zero-filled NCHW map tensor.
struct MapTensor {
  Buffer buf;
  size_t b = 0, c = 0, h = 0, w = 0;
  MapTensor() = default;
  MapTensor(Runtime& rt, size_t batch, size_t channels, size_t height, size_t width);
  size_t size() const { return b * c * h * w; }
  MapView view() const { return {buf.mem(), 0, b, c, h, w, c * h * w}; }
};

// Host copies of a view (row-major [c][n] / [b][c][h][w]) and uploads into it.
std::vector<float> download(Runtime& rt, const PointView& v);
void upload(Runtime& rt, const PointView& v, const std::vector<float>& rows_by_n);
std::vector<float> download(Runtime& rt, const MapView& v);
void upload(Runtime& rt, const MapView& v, const std::vector<float>& data);

}  // namespace skirt::nn
