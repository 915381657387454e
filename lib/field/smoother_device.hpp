// smoother_device.hpp: DeviceRelaxer, the device half of the smoother (kernels/field_smooth.cl): one
// level's fields in the padded-row layout (rows of nx + 4, two replicated voxels each side), relaxation
// passes, projection and the paper's energy. Used by smooth_field(), the benchmark and the Poisson
// reconstruction of lib/mesh (one channel, inputs built on the device).
#pragma once

#include <vector>

#include "field/field_grid.hpp"
#include "runtime/buffer.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::field {

// Host <-> device layout: rows of nx voxels become rows of nx + 4 with 2 replicated voxels each side.
std::vector<float> pad_rows(const std::vector<float>& f, int nx);
std::vector<float> unpad_rows(const std::vector<float>& f, int nx);

class DeviceRelaxer {
 public:
  DeviceRelaxer(Runtime& rt, int num_joints) : rt_(rt), J_(num_joints) {}

  // Uploads one level: anchor = beta * W_nn [J][voxels], keep = 1 - beta [voxels] (empty: zeros), start [J][voxels]
  // (empty: zeros, filled on the device).
  void begin(const GridSpec& g, const std::vector<float>& anchor, const std::vector<float>& keep,
             const std::vector<float>& start);
  // The same with anchor and keep already on the device in the padded layout (rows of nx + 4, the
  // replicated columns filled); takes ownership of both buffers.
  void begin_device(const GridSpec& g, Buffer anchor_padded, Buffer keep_padded, const std::vector<float>& start);
  // Replaces the current field (same grid and inputs).
  void restart(const std::vector<float>& start);
  // Enqueues one relaxation pass (cur -> other, then swap) without reading anything back.
  void relax_async();
  // One pass; returns the largest weight change (a reduction kernel, then a read-back).
  float pass();
  void project();
  // The update one pass would make, keep * mean124(W) + anchor - W, in the padded layout (interior
  // columns only are written); valid until the next call on this relaxer. The field is left as it is.
  const Buffer& update();
  // The level's buffers in the padded layout, for transfers between grids (lib/mesh's multigrid): the
  // current field, the anchor (writable: a correction level's right-hand side) and keep.
  Buffer& field() { return cur_; }
  Buffer& anchor() { return anchor_; }
  const Buffer& keep() const { return keep_; }
  const GridSpec& grid() const { return g_; }
  double energy();              // the paper's energy of the current field
  std::vector<float> result();  // current field [J][voxels]
  // Bytes one relaxation pass must move at least: read W, anchor, keep; write W' (a fused ideal).
  size_t bytes_per_pass() const;

 private:
  void allocate(const GridSpec& g, const std::vector<float>& start);
  void box(int mode);  // 0: relax cur -> oth and swap; 1: Laplacian of cur -> oth; 2: update of cur -> oth
  Runtime& rt_;
  int J_;
  GridSpec g_;
  int nvox_ = 0, npad_ = 0, gx_ = 0, gy_ = 0;
  size_t groups_ = 0, egroups_ = 0;
  Buffer cur_, oth_, tmp_, anchor_, keep_, gmax_, esum_;  // tmp_: in-plane sums
};

}  // namespace skirt::field
