// stage.hpp: one training/inference stage over a bound network: a batch of frames goes in (joint
// transforms, posed body, posmaps, scans: device copies from a FrameStore), the network runs, the
// composition poses its output, and — in training — the SkiRT losses (method.md §4) produce
// gradients that flow back through composition and network. Shared by the coarse stage, the fine
// stage, POP and the ablations; which parts run is decided by the config.
#pragma once

#include <map>
#include <memory>
#include <string>

#include "geometry/losses.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"
#include "model/compose.hpp"
#include "model/config.hpp"
#include "model/networks.hpp"
#include "model/stage_network.hpp"
#include "model/subject.hpp"
#include "nn/adam.hpp"

namespace skirt::model {

// Loss-term slots in the workspace.
enum Slot : int { kS2m = 0, kM2s, kNormal, kRgl, kLbs, kReproj, kAdaptMean, kAdaptVar, kNumSlots };

struct StepLosses {
  double total = 0;
  std::map<std::string, double> terms;  // unweighted terms
};

// What a Stage runs on besides its network; the buffers must outlive it.
struct StageInputs {
  const QueryData* queries = nullptr;  // the query set the network is bound to
  int frames = 1;                      // frames per batch
  // The base points [3][Q] (coarse points or canonical body), shared by the frames.
  const Buffer* base = nullptr;
  const Buffer* w_fixed = nullptr;   // the fixed weights [J][Q] where the network does not predict them
  const Buffer* w_target = nullptr;  // the field's weights [J][Q] (the L_LBS target), or null
  bool is_coarse = false;            // the batch's posed bodies at the coarse queries, else the fine ones
};

// The coarse stage's inputs: the canonical body's points and weights at the coarse queries.
StageInputs coarse_stage_inputs(const QueryData& coarse_queries, int frames);
// The fine stage's inputs for the config's weights: the body's (POP), the field's (ablation b) or none
// (predicted). w_field: the field's weights at the base points (also the L_LBS target), or null.
StageInputs fine_stage_inputs(const ModelConfig& cfg, const QueryData& fine_queries, int frames, const Buffer& base,
                              const Buffer* w_field);

class Stage {
 public:
  Stage(Runtime& rt, const ModelConfig& cfg, const Subject& s, std::unique_ptr<StageNetwork> net,
        const StageInputs& in);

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
  const Buffer& pred_normals() const { return pred_normals_; }
  const geometry::PointBatch& scan() const { return scan_; }
  const Buffer& scan_normals() const { return scan_normals_; }
  int frames() const { return frames_; }
  int Q() const { return queries_.Q; }

 private:
  ComposeArgs compose_args() const;
  const ModelConfig& cfg_;
  const Subject& subject_;
  const QueryData& queries_;
  int frames_;
  std::unique_ptr<StageNetwork> net_;
  const Buffer& base_;
  const Buffer* w_fixed_;
  const Buffer* w_target_;
  bool is_coarse_;
  bool reproj_, lbs_loss_;
  bool per_frame_bhat_ = false;  // frame_bhat_ holds the batch's per-frame b-hat (else queries_.d_bhat is shared)
  int joints_;
  // The loaded batch: joint transforms [F][J][12], posed bodies and per-frame b-hat [F][3][Q], the
  // L_LBS target in geometry layout, the frame indices (load's gathers).
  Buffer transforms_, posed_body_, frame_bhat_, w_target_geo_, batch_idx_dev_;
  StagedWrite batch_idx_upload_, scan_counts_upload_;  // load's two uploads, without a host sync each
  geometry::PointBatch pred_, scan_;
  // Composition outputs in geometry layout: normals, displacement, L_reproj residual, blended weights.
  Buffer pred_normals_, displacement_, residual_, w_geo_, scan_normals_;
  // Their gradients, and the network-layout gradients of r, n-hat and the weights.
  Buffer grad_points_, grad_normals_, grad_displacement_, grad_residual_, grad_w_geo_;
  nn::PointTensor grad_coord_, grad_normal_, grad_weights_;
  geometry::PointGrid grid_pred_, grid_scan_, grid_adapt_;
  // Nearest neighbours (index, squared distance): of each scan point among the predictions, and back.
  Buffer scan_nn_idx_, scan_nn_d2_, pred_nn_idx_, pred_nn_d2_;
  Buffer radius_, lambda_, adapt_frame_stats_;
  Buffer reproj_gate_;  // L_reproj's weights with loss.reproj_offset: lambda where the base is close to the body
  Buffer rgl_weight_;   // L_rgl's per-point weights with loss.rgl_off_legs: 1 on the leg queries, the factor off them
  std::unique_ptr<geometry::LossWorkspace> loss_ws_;
};

// Adam's options of the config: the network and code learning rates as its two groups.
nn::AdamOptions adam_options(const ModelConfig& cfg);

// One optimisation step of a stage, what the trainer runs and bench_train_step times: load the
// batch idx of the store, forward, losses and backward, the latent L2 gradient (weight `latent`) on
// the code range [code_off, code_off + code_n), Adam, zero gradients. Phases are logged
// (runtime/phase_log.hpp) as load, <net phases>, compose_fwd, knn, losses, compose_bwd, adam.
StepLosses train_step(Runtime& rt, Stage& stage, const FrameStore& st, const std::vector<int>& idx, int epoch,
                      nn::Adam& adam, nn::ParameterStore& store, size_t code_off, size_t code_n, float latent);

}  // namespace skirt::model
