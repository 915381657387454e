// trainer.hpp: SkiRT training end to end (method.md §6): the coarse stage (when the config uses
// coarse base points), the canonical coarse points at the fine queries, then the fine stage with the
// learned (or fixed) skinning weights; Adam with separate rates for networks and codes; checkpoints
// written atomically every N epochs and at the end of each stage, from which an interrupted run
// resumes and ends where an uninterrupted one would; a progress callback that can cancel.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "model/avatar.hpp"
#include "model/capture.hpp"
#include "model/config.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::model {

struct TrainProgress {
  std::string stage;  // "coarse", "field" (the LBS field and warm-up, one step) or "fine"
  int epoch = 0, epochs = 0, step = 0, steps = 0;
  double loss = 0;                      // weighted total of the last step
  std::map<std::string, double> terms;  // unweighted terms of the last step
  // The one estimate of the whole job (all stages, job_estimate.hpp): seconds since train() started,
  // seconds left (< 0 until something is measured) and the share of the job's time done.
  double elapsed_seconds = 0, eta_seconds = 0, fraction = 0;
};

struct TrainOptions {
  std::string checkpoint_dir;  // "" = no checkpoints (and no resume); stale *.ckpt.tmp.* files removed on open
  bool resume = true;          // continue from checkpoints found in checkpoint_dir
  // Called after every step; return false to cancel (train() then throws Error(kCancelled) after
  // writing a checkpoint of the last finished epoch).
  std::function<bool(const TrainProgress&)> progress;
  int stop_after_epochs = -1;  // for tests: stop (as if interrupted) after this many epochs in this call
};

struct TrainResult {
  Avatar avatar;
  bool finished = false;   // false when stopped by stop_after_epochs
  nlohmann::json history;  // per stage: epoch -> mean losses; "resumed": where resumed runs started
};

// What a checkpoint file holds, for tools and tests: inspect_checkpoint reads and checks the file as
// training does (Error(kFormat/kVersion/kIo) naming the file when it is damaged, foreign or newer).
struct CheckpointInfo {
  int epochs_done = 0;     // epochs of its stage done
  nlohmann::json history;  // as TrainResult::history; "resumed": [{"stage", "epoch"}...] of resumed runs
};
CheckpointInfo inspect_checkpoint(const std::string& path);

// body_spec says how to rebuild the body later ({"kind": "procedural", ...}); it goes into the avatar.
// The avatar has one outfit, named `outfit`.
TrainResult train(Runtime& rt, const ModelConfig& cfg, const Capture& capture, const nlohmann::json& body_spec,
                  const TrainOptions& options = {}, const std::string& outfit = "default");

// Several outfits of one body (POP/SkiRT's n_outfits): captures[k] is outfit k (all of the same body
// and shape, else kInvalidArgument), names[k] its name (unique, check_outfit_name). One coarse network
// with a z_coarse per outfit and one fine network (UNet, decoder, LBS network) with a z_fine per
// outfit; each batch holds frames of one outfit, the outfits' batches shuffled together per epoch;
// each outfit's canonical coarse points (and field weights there) come from its own z_coarse; the
// LBS warm-up runs on outfit 0. With one capture it is train() exactly.
TrainResult train_outfits(Runtime& rt, const ModelConfig& cfg, const std::vector<Capture>& captures,
                          const std::vector<std::string>& names, const nlohmann::json& body_spec,
                          const TrainOptions& options = {});

}  // namespace skirt::model
