// tensor.cpp: allocation and host transfer of point and map tensors.
#include "nn/tensor.hpp"

#include <algorithm>
#include <string>

#include "base/error.hpp"
#include "runtime/runtime.hpp"

namespace skirt::nn {

PointView PointView::rows(size_t r0, size_t count) const {
  require(
      r0 + count <= c, ErrorCode::kInvalidSize,
      "PointView::rows: rows [" + std::to_string(r0) + ", " + std::to_string(r0 + count) + ") of " + std::to_string(c));
  return {mem, off + r0 * ld, count, n, ld};
}

MapView MapView::channels(size_t c0, size_t count) const {
  require(
      c0 + count <= c, ErrorCode::kInvalidSize,
      "MapView::channels: [" + std::to_string(c0) + ", " + std::to_string(c0 + count) + ") of " + std::to_string(c));
  return {mem, off + c0 * h * w, b, count, h, w, bs};
}

PointTensor::PointTensor(Runtime& rt, size_t channels, size_t points)
    : buf(rt, std::max<size_t>(1, channels * pad_points(points)) * sizeof(float)),
      c(channels),
      n(points),
      ld(pad_points(points)) {
  buf.fill(rt, 0.f);
}

std::vector<float> PointTensor::download(Runtime& rt) const { return nn::download(rt, view()); }
void PointTensor::upload(Runtime& rt, const std::vector<float>& v) { nn::upload(rt, view(), v); }

MapTensor::MapTensor(Runtime& rt, size_t batch, size_t channels, size_t height, size_t width)
    : buf(rt, std::max<size_t>(1, batch * channels * height * width) * sizeof(float)),
      b(batch),
      c(channels),
      h(height),
      w(width) {
  buf.fill(rt, 0.f);
}

namespace {
// Reads/writes `count` floats at element offset `off` of a cl_mem (blocking).
void read_floats(Runtime& rt, cl_mem m, size_t off, size_t count, float* dst) {
  cl_check(clEnqueueReadBuffer(rt.queue(), m, CL_TRUE, off * 4, count * 4, dst, 0, nullptr, nullptr),
           "clEnqueueReadBuffer(nn tensor)");
}
void write_floats(Runtime& rt, cl_mem m, size_t off, size_t count, const float* src) {
  cl_check(clEnqueueWriteBuffer(rt.queue(), m, CL_TRUE, off * 4, count * 4, src, 0, nullptr, nullptr),
           "clEnqueueWriteBuffer(nn tensor)");
}
}  // namespace

std::vector<float> download(Runtime& rt, const PointView& v) {
  std::vector<float> out(v.c * v.n);
  for (size_t r = 0; r < v.c && v.n; ++r) read_floats(rt, v.mem, v.off + r * v.ld, v.n, out.data() + r * v.n);
  return out;
}

void upload(Runtime& rt, const PointView& v, const std::vector<float>& d) {
  require(d.size() == v.c * v.n, ErrorCode::kInvalidSize,
          "nn::upload: " + std::to_string(d.size()) + " floats for a " + std::to_string(v.c) + " x " +
              std::to_string(v.n) + " point view");
  for (size_t r = 0; r < v.c && v.n; ++r) write_floats(rt, v.mem, v.off + r * v.ld, v.n, d.data() + r * v.n);
}

std::vector<float> download(Runtime& rt, const MapView& v) {
  std::vector<float> out(v.b * v.c * v.hw());
  for (size_t b = 0; b < v.b && !out.empty(); ++b)
    read_floats(rt, v.mem, v.off + b * v.bs, v.c * v.hw(), out.data() + b * v.c * v.hw());
  return out;
}

void upload(Runtime& rt, const MapView& v, const std::vector<float>& d) {
  require(
      d.size() == v.b * v.c * v.hw(), ErrorCode::kInvalidSize,
      "nn::upload: " + std::to_string(d.size()) + " floats for a map view of " + std::to_string(v.b * v.c * v.hw()));
  for (size_t b = 0; b < v.b && !d.empty(); ++b)
    write_floats(rt, v.mem, v.off + b * v.bs, v.c * v.hw(), d.data() + b * v.c * v.hw());
}

}  // namespace skirt::nn
