// buffer.hpp: Buffer, a move-only RAII owner of a cl_mem, with blocking host<->device copies, and
// StagedWrite, small uploads without a host sync.
#pragma once

#include <cstddef>
#include <vector>

#include "runtime/cl.hpp"

namespace skirt {

class Runtime;

class Buffer {
 public:
  Buffer() = default;
  // Allocates `bytes` (at least 1) on the runtime's context. Throws kOutOfMemory on failure.
  Buffer(Runtime& rt, size_t bytes, cl_mem_flags flags = CL_MEM_READ_WRITE);
  // Takes ownership of an existing cl_mem (retain=true adds a reference first).
  static Buffer adopt(cl_mem mem, size_t bytes, bool retain);
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  cl_mem mem() const { return mem_; }
  size_t bytes() const { return bytes_; }
  size_t floats() const { return bytes_ / sizeof(float); }
  explicit operator bool() const { return mem_ != nullptr; }

  // Blocking copies on rt's queue; offsets and sizes in bytes.
  void write(Runtime& rt, const void* src, size_t bytes, size_t offset = 0);
  void read(Runtime& rt, void* dst, size_t bytes, size_t offset = 0) const;
  // Fills `bytes` from `offset` with a float value (a kernel, so it works on every 1.2 device).
  void fill(Runtime& rt, float value, size_t bytes = 0, size_t offset = 0);

  // Convenience: a buffer initialised from floats, and a full read back to floats.
  static Buffer from(Runtime& rt, const std::vector<float>& v);
  std::vector<float> to_vector(Runtime& rt) const;

 private:
  cl_mem mem_ = nullptr;
  size_t bytes_ = 0;
};

// Small per-step uploads (a batch's frame indices) without a host sync: write() keeps its own copy of
// the bytes and enqueues a non-blocking write from it, after waiting for its previous write to finish
// (long done in practice: a step reads its losses back), so the copy is never changed under the queue.
class StagedWrite {
 public:
  StagedWrite() = default;
  ~StagedWrite();
  StagedWrite(const StagedWrite&) = delete;
  StagedWrite& operator=(const StagedWrite&) = delete;
  void write(Runtime& rt, Buffer& dst, const void* src, size_t bytes);

 private:
  std::vector<unsigned char> host_;
  cl_event done_ = nullptr;
};

// The size in bytes of an OpenCL buffer (CL_MEM_SIZE).
size_t mem_bytes(cl_mem m);

// A block gather, in floats: block f of dst (dst_off + f * dst_stride, len floats) = block idx[f] of src
// (src_off + idx[f] * src_stride), for every f < idx.size(), in one launch (a training step's batch
// assembled from the stored frames: one clEnqueueCopyBuffer per block ran as one serial memcpy each).
// idx_dev: the device copy of idx (int32[idx.size()]), written by the caller, which may share it
// between gathers; idx itself bounds-checks the source.
struct BlockGather {
  size_t src_off = 0, src_stride = 0, dst_off = 0, dst_stride = 0, len = 0;
};
void gather_blocks(Runtime& rt, const Buffer& src, const Buffer& dst, const BlockGather& g, const std::vector<int>& idx,
                   const Buffer& idx_dev);
void gather_blocks(Runtime& rt, const Buffer& src, cl_mem dst, const BlockGather& g, const std::vector<int>& idx,
                   const Buffer& idx_dev);

}  // namespace skirt
