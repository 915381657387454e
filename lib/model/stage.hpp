// stage.hpp: one training/inference stage over a bound network: a batch of frames goes in (joint
// transforms, posed body, posmaps, scans: device copies from a FrameStore), the network runs, the
// composition poses its output, and — in training — the SkiRT losses (method.md §4) produce
// gradients that flow back through composition and network. Shared by the coarse stage, the fine
// stage, POP and the ablations; which parts run is decided by the config.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>

#include "geometry/losses.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"
#include "model/compose.hpp"
#include "model/config.hpp"
#include "model/networks.hpp"
#include "model/subject.hpp"
#include "nn/adam.hpp"

namespace skirt::model {

// Loss-term slots in the workspace.
enum Slot : int { kS2m = 0, kM2s, kNormal, kRgl, kLbs, kReproj, kAdaptMean, kAdaptVar, kNumSlots };

struct StepLosses {
  double total = 0;
  std::map<std::string, double> terms;  // unweighted terms
};

// Which network the stage drives.
struct StageNet {
  std::function<void(bool training)> forward;
  std::function<void(const nn::PointView& dr, const nn::PointView& dn, const nn::PointView* dw)> backward;
  std::function<nn::PointView()> coord, normal;
  std::function<nn::PointView()> weights;   // predicted weights [J][ld], or empty
  std::function<nn::MapView()> unet_input;  // posmap input, or empty
  size_t ld = 0;
};

class Stage {
 public:
  // base: the base points (coarse points or canonical body) as a shared [3][Q] field; w_fixed: the
  // fixed weights [J][Q] when the net does not predict them; w_target: the field's weights [J][Q]
  // (the L_LBS target) or null.
  Stage(Runtime& rt, const ModelConfig& cfg, const Subject& s, const QueryData& q, int frames, StageNet net,
        const Buffer& base, const Buffer* w_fixed, const Buffer* w_target, bool is_coarse);

  // Copies frames idx[0..frames) of the store into the batch buffers (A, posed body, its per-frame
  // b-hat when the store has one and the stage uses L_reproj, posmaps, scans).
  void load(Runtime& rt, const FrameStore& store, const std::vector<int>& idx);
  // Copies joint transforms (and posmaps) of frames [first, first + count), count <= frames(), for
  // inference only (slots past count keep their previous contents).
  void load_poses(Runtime& rt, const PosedFrames& posed, int first, int count);
  // Re-reads the L_LBS target after the caller changed w_target's contents (another outfit's).
  void refresh_lbs_target(Runtime& rt);
  // Forward + compose (points, normals in geometry layout).
  void forward(Runtime& rt, bool training);
  // Losses and backward (after forward(training=true)); returns the loss values (one host read).
  StepLosses losses_and_backward(Runtime& rt, int epoch);

  const geometry::PointBatch& pred() const { return pred_; }
  const Buffer& pred_normals() const { return n_; }
  const geometry::PointBatch& scan() const { return scan_; }
  const Buffer& scan_normals() const { return scan_n_; }
  int frames() const { return frames_; }
  int Q() const { return q_.Q; }

 private:
  ComposeArgs compose_args() const;
  const ModelConfig& cfg_;
  const Subject& s_;
  const QueryData& q_;
  int frames_;
  StageNet net_;
  const Buffer& base_;
  const Buffer* w_fixed_;
  const Buffer* w_target_;
  bool coarse_;
  bool reproj_, lbs_loss_;
  bool frame_bhat_ = false;  // bhat_ holds the batch's per-frame b-hat (else q_.d_bhat is shared)
  int J_;
  Buffer A_, b_, bhat_, w_target_geo_;
  Buffer idx_dev_;  // the frame indices of the loaded batch (load's gathers)
  geometry::PointBatch pred_, scan_;
  Buffer n_, disp_, e_, w_geo_, scan_n_;
  Buffer dx_, dn_, ddisp_, de_, dw_geo_;
  nn::PointTensor dr_, dnh_, dw_;
  geometry::PointGrid grid_pred_, grid_scan_, grid_adapt_;
  Buffer idx_s2p_, d2_s2p_, idx_p2s_, d2_p2s_, radius_, lambda_, adapt_frame_stats_;
  std::unique_ptr<geometry::LossWorkspace> ws_;
};

// The StageNet of each network (the callbacks capture rt and the network by reference).
StageNet coarse_stage_net(Runtime& rt, CoarseNet& n);
StageNet fine_stage_net(Runtime& rt, FineNet& n);

// Adam's options of the config: the network and code learning rates as its two groups.
nn::AdamOptions adam_options(const ModelConfig& cfg);

// One optimisation step of a stage, what the trainer runs and bench_train_step times: load the
// batch idx of the store, forward, losses and backward, the latent L2 gradient (weight `latent`) on
// the code range [code_off, code_off + code_n), Adam, zero gradients. Phases are logged
// (runtime/phase_log.hpp) as load, <net phases>, compose_fwd, knn, losses, compose_bwd, adam.
StepLosses train_step(Runtime& rt, Stage& stage, const FrameStore& st, const std::vector<int>& idx, int epoch,
                      nn::Adam& adam, nn::ParameterStore& store, size_t code_off, size_t code_n, float latent);

}  // namespace skirt::model
