// buffer.cpp: Buffer allocation, copies and fills.
#include "runtime/buffer.hpp"

#include <algorithm>
#include <string>
#include <utility>

#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt {

Buffer::Buffer(Runtime& rt, size_t bytes, cl_mem_flags flags) : bytes_(bytes) {
  if (bytes > rt.info().max_alloc_bytes && rt.info().max_alloc_bytes > 0)
    fail(ErrorCode::kOutOfMemory, "buffer of " + std::to_string(bytes) +
                                      " bytes exceeds the device's largest allocation (" +
                                      std::to_string(rt.info().max_alloc_bytes) + " bytes)");
  cl_int err = CL_SUCCESS;
  mem_ = clCreateBuffer(rt.context(), flags, bytes == 0 ? 4 : bytes, nullptr, &err);
  if (err != CL_SUCCESS) {
    mem_ = nullptr;
    cl_check(err, ("clCreateBuffer(" + std::to_string(bytes) + " bytes)").c_str());
  }
}

Buffer Buffer::adopt(cl_mem mem, size_t bytes, bool retain) {
  Buffer b;
  if (retain && mem) clRetainMemObject(mem);
  b.mem_ = mem;
  b.bytes_ = bytes;
  return b;
}

Buffer::~Buffer() {
  if (mem_) clReleaseMemObject(mem_);
}

Buffer::Buffer(Buffer&& o) noexcept : mem_(std::exchange(o.mem_, nullptr)), bytes_(std::exchange(o.bytes_, 0)) {}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    if (mem_) clReleaseMemObject(mem_);
    mem_ = std::exchange(o.mem_, nullptr);
    bytes_ = std::exchange(o.bytes_, 0);
  }
  return *this;
}

void Buffer::write(Runtime& rt, const void* src, size_t bytes, size_t offset) {
  require(offset + bytes <= bytes_, ErrorCode::kInvalidSize, "Buffer::write past the end of the buffer");
  if (bytes == 0) return;
  cl_check(clEnqueueWriteBuffer(rt.queue(), mem_, CL_TRUE, offset, bytes, src, 0, nullptr, nullptr),
           "clEnqueueWriteBuffer");
}

void Buffer::read(Runtime& rt, void* dst, size_t bytes, size_t offset) const {
  require(offset + bytes <= bytes_, ErrorCode::kInvalidSize, "Buffer::read past the end of the buffer");
  if (bytes == 0) return;
  cl_check(clEnqueueReadBuffer(rt.queue(), mem_, CL_TRUE, offset, bytes, dst, 0, nullptr, nullptr),
           "clEnqueueReadBuffer");
}

void Buffer::fill(Runtime& rt, float value, size_t bytes, size_t offset) {
  if (bytes == 0) bytes = bytes_ - offset;
  require(offset + bytes <= bytes_ && offset % 4 == 0 && bytes % 4 == 0, ErrorCode::kInvalidSize,
          "Buffer::fill: range must be inside the buffer and float-aligned");
  if (bytes == 0) return;
  cl_kernel k = rt.kernel("util", "skirt_util_fill");
  const cl_uint n = static_cast<cl_uint>(bytes / 4), off = static_cast<cl_uint>(offset / 4);
  set_args(k, *this, off, n, value);
  launch1d(rt, k, (n + 15) / 16, 64);  // 16 floats per work-item
}

size_t mem_bytes(cl_mem m) {
  size_t s = 0;
  cl_check(clGetMemObjectInfo(m, CL_MEM_SIZE, sizeof(s), &s, nullptr), "clGetMemObjectInfo(CL_MEM_SIZE)");
  return s;
}

void gather_blocks(Runtime& rt, const Buffer& src, cl_mem dst, const BlockGather& g, const std::vector<int>& idx,
                   const Buffer& idx_dev) {
  if (idx.empty() || g.len == 0) return;
  require(dst != nullptr, ErrorCode::kInvalidArgument, "gather_blocks: destination is NULL");
  const size_t dst_floats = mem_bytes(dst) / sizeof(float);
  require(idx_dev.bytes() >= idx.size() * sizeof(int), ErrorCode::kInvalidSize, "gather_blocks: idx_dev too small");
  for (int i : idx)
    require(i >= 0 && g.src_off + size_t(i) * g.src_stride + g.len <= src.floats(), ErrorCode::kInvalidSize,
            "gather_blocks: source block " + std::to_string(i) + " outside the buffer");
  const size_t dst_end = g.dst_off + (idx.size() - 1) * g.dst_stride + g.len;
  require(dst_end <= dst_floats, ErrorCode::kInvalidSize, "gather_blocks: destination blocks outside the buffer");
  const size_t u32max = size_t(1) << 32;
  require(g.src_off < u32max && g.src_stride < u32max && dst_end < u32max, ErrorCode::kInvalidSize,
          "gather_blocks: offsets beyond 2^32 floats");
  cl_kernel k = rt.kernel("util", "skirt_util_gather_blocks");
  set_args(k, src, cl_uint(g.src_off), cl_uint(g.src_stride), dst, cl_uint(g.dst_off), cl_uint(g.dst_stride),
           cl_uint(g.len), idx_dev);
  launch2d(rt, k, (g.len + 15) / 16, idx.size(), std::min<size_t>(16, (g.len + 15) / 16), 1);
}

void gather_blocks(Runtime& rt, const Buffer& src, const Buffer& dst, const BlockGather& g, const std::vector<int>& idx,
                   const Buffer& idx_dev) {
  gather_blocks(rt, src, dst.mem(), g, idx, idx_dev);
}

Buffer Buffer::from(Runtime& rt, const std::vector<float>& v) {
  Buffer b(rt, v.size() * sizeof(float));
  b.write(rt, v.data(), v.size() * sizeof(float));
  return b;
}

std::vector<float> Buffer::to_vector(Runtime& rt) const {
  std::vector<float> v(bytes_ / sizeof(float));
  read(rt, v.data(), v.size() * sizeof(float));
  return v;
}

StagedWrite::~StagedWrite() {
  if (done_) {
    clWaitForEvents(1, &done_);
    clReleaseEvent(done_);
  }
}

void StagedWrite::write(Runtime& rt, Buffer& dst, const void* src, size_t bytes) {
  require(bytes <= dst.bytes(), ErrorCode::kInvalidSize, "StagedWrite: past the end of the buffer");
  if (done_) {
    const cl_int wait = clWaitForEvents(1, &done_);
    clReleaseEvent(done_);
    done_ = nullptr;
    cl_check(wait, "clWaitForEvents (staged write)");
  }
  if (bytes == 0) return;
  const auto* p = static_cast<const unsigned char*>(src);
  host_.assign(p, p + bytes);
  cl_check(clEnqueueWriteBuffer(rt.queue(), dst.mem(), CL_FALSE, 0, bytes, host_.data(), 0, nullptr, &done_),
           "clEnqueueWriteBuffer (staged)");
}

}  // namespace skirt
