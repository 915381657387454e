// smoother_device.cpp: DeviceRelaxer, buffers and launches of kernels/field_smooth.cl.
#include "field/smoother_device.hpp"

#include <algorithm>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::field {
namespace {
constexpr int kTileX = 32, kTileY = 4;  // work-group of the per-voxel kernels
constexpr int kRowsPerItem = 16;        // rows per work-item of the change reduction
}  // namespace

std::vector<float> pad_rows(const std::vector<float>& f, int nx) {
  const size_t rows = f.size() / nx;
  std::vector<float> out(rows * (nx + 4));
  for (size_t r = 0; r < rows; ++r) {
    const float* src = f.data() + r * nx;
    float* dst = out.data() + r * (nx + 4);
    dst[0] = dst[1] = src[0];
    std::copy(src, src + nx, dst + 2);
    dst[nx + 2] = dst[nx + 3] = src[nx - 1];
  }
  return out;
}

std::vector<float> unpad_rows(const std::vector<float>& f, int nx) {
  const size_t rows = f.size() / (nx + 4);
  std::vector<float> out(rows * nx);
  for (size_t r = 0; r < rows; ++r) std::copy_n(f.data() + r * (nx + 4) + 2, nx, out.data() + r * nx);
  return out;
}

void DeviceRelaxer::allocate(const GridSpec& g, const std::vector<float>& start) {
  g_ = g;
  nvox_ = static_cast<int>(g.voxels());
  npad_ = (g.n[0] + 4) * g.n[1] * g.n[2];
  const size_t bytes = static_cast<size_t>(npad_) * J_ * sizeof(float);
  if (start.empty()) {
    cur_ = Buffer(rt_, bytes);
    cur_.fill(rt_, 0.f);
  } else {
    cur_ = Buffer::from(rt_, pad_rows(start, g.n[0]));
  }
  oth_ = Buffer(rt_, bytes);
  gx_ = static_cast<int>(div_up(g.n[0], kTileX));
  gy_ = static_cast<int>(div_up(g.n[1], kTileY));
  groups_ = div_up(static_cast<size_t>(g.n[1]) * g.n[2] * J_, kRowsPerItem);
  tmp_ = Buffer(rt_, g.voxels() * J_ * sizeof(float));
  gmax_ = Buffer(rt_, groups_ * sizeof(float));
  egroups_ = div_up(g.voxels(), 256);
  esum_ = Buffer(rt_, egroups_ * sizeof(float));
}

void DeviceRelaxer::begin(const GridSpec& g, const std::vector<float>& anchor, const std::vector<float>& keep,
                          const std::vector<float>& start) {
  allocate(g, start);
  if (anchor.empty()) {
    anchor_ = Buffer(rt_, static_cast<size_t>(npad_) * J_ * sizeof(float));
    anchor_.fill(rt_, 0.f);
  } else {
    anchor_ = Buffer::from(rt_, pad_rows(anchor, g.n[0]));
  }
  if (keep.empty()) {
    keep_ = Buffer(rt_, static_cast<size_t>(npad_) * sizeof(float));
    keep_.fill(rt_, 0.f);
  } else {
    keep_ = Buffer::from(rt_, pad_rows(keep, g.n[0]));
  }
}

void DeviceRelaxer::begin_device(const GridSpec& g, Buffer anchor_padded, Buffer keep_padded,
                                 const std::vector<float>& start) {
  allocate(g, start);
  require(anchor_padded.floats() >= static_cast<size_t>(npad_) * J_ && keep_padded.floats() >= size_t(npad_),
          ErrorCode::kInvalidSize, "DeviceRelaxer::begin_device: anchor or keep buffer smaller than the padded grid");
  anchor_ = std::move(anchor_padded);
  keep_ = std::move(keep_padded);
}

void DeviceRelaxer::restart(const std::vector<float>& start) {
  const std::vector<float> padded = pad_rows(start, g_.n[0]);
  cur_.write(rt_, padded.data(), padded.size() * sizeof(float));
}

void DeviceRelaxer::box(int mode) {
  const int nx = g_.n[0], ny = g_.n[1], nz = g_.n[2];
  const size_t zj = static_cast<size_t>(nz) * J_;
  cl_kernel kxy = rt_.kernel("field_smooth", "skirt_field_box_xy");
  set_args(kxy, cur_, tmp_, nx, ny, nz, J_);
  launch3d(rt_, kxy, {size_t(gx_) * kTileX, size_t(gy_) * kTileY, zj}, {size_t(kTileX), size_t(kTileY), 1});
  cl_kernel kz = rt_.kernel("field_smooth", "skirt_field_relax_z");
  for (int j = 0; j < J_; ++j) {  // one launch per joint keeps the channel index uniform (no division)
    set_args(kz, tmp_, cur_, oth_, anchor_, keep_, nx, ny, nz, j, mode);
    launch3d(rt_, kz, {size_t(gx_) * kTileX, size_t(gy_) * kTileY, size_t(nz)}, {size_t(kTileX), size_t(kTileY), 1});
  }
  if (mode != 0) return;  // the Laplacian and the update are read at interior columns only
  cl_kernel kh = rt_.kernel("field_smooth", "skirt_field_halo");
  const int rows = ny * nz * J_;
  set_args(kh, oth_, nx, rows);
  launch1d(rt_, kh, static_cast<size_t>(rows), 64);
  std::swap(cur_, oth_);
}

void DeviceRelaxer::relax_async() { box(0); }

float DeviceRelaxer::pass() {
  box(0);
  // After the swap, oth_ holds the previous field.
  const int rows = g_.n[1] * g_.n[2] * J_;
  cl_kernel k = rt_.kernel("field_smooth", "skirt_field_padded_reduce");
  set_args(k, cur_, oth_, g_.n[0], rows, kRowsPerItem, 0, gmax_);  // op 0: max |a - b|
  launch1d(rt_, k, groups_, 64);
  std::vector<float> m(groups_);
  gmax_.read(rt_, m.data(), groups_ * sizeof(float));
  return *std::max_element(m.begin(), m.end());
}

void DeviceRelaxer::project() {
  cl_kernel k = rt_.kernel("field_smooth", "skirt_field_project");
  set_args(k, cur_, npad_, J_);
  launch1d(rt_, k, static_cast<size_t>(npad_), 256);
}

const Buffer& DeviceRelaxer::update() {
  box(2);
  return oth_;
}

double DeviceRelaxer::energy() {
  box(1);
  cl_kernel k = rt_.kernel("field_smooth", "skirt_field_energy");
  set_args(k, oth_, g_.n[0], nvox_, npad_, J_, esum_);
  launch1d(rt_, k, static_cast<size_t>(nvox_), 256);
  std::vector<float> s(egroups_);
  esum_.read(rt_, s.data(), egroups_ * sizeof(float));
  double e = 0.0;
  for (float x : s) e += x;
  return e / nvox_;
}

std::vector<float> DeviceRelaxer::result() { return unpad_rows(cur_.to_vector(rt_), g_.n[0]); }

size_t DeviceRelaxer::bytes_per_pass() const {
  return (static_cast<size_t>(3) * J_ + 1) * static_cast<size_t>(nvox_) * sizeof(float);
}

}  // namespace skirt::field
