// sequence.hpp: one synthetic capture sequence: the body driven by a motion, the outfit simulated
// frame by frame (after a settling lead-in from the rest pose), and per frame what a capture gives:
// the scan, the body's pose/shape/translation and the posed body.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "body/body_model.hpp"
#include "synth/cloth.hpp"
#include "synth/garment.hpp"
#include "synth/motion.hpp"
#include "synth/scan.hpp"

namespace skirt::synth {

struct SynthOptions {
  OutfitKind outfit = OutfitKind::kShortSkirt;
  int frames = 200;  // per split
  float fps = 30.f;
  uint32_t seed = 1;
  bool use_bvh = false;  // BVH clips when available, else the procedural cycle
  BvhMotionOptions bvh;
  // Procedural programs to use instead of default_program (empty = the default for that split).
  std::vector<MotionSegment> program_train, program_test;
  int settle_frames = 30;  // lead-in from the rest pose into frame 0 (not output)
  float garment_resolution = 1.f;
  ClothParams cloth;
  ScanOptions scan;
  bool make_scans = true;  // false: simulate only (scan fields stay empty)
  // Express every output frame with zero global orientation and the pelvis at its rest position
  // (the convention of the SkiRT/POP data): points, normals, bodies and garments are moved rigidly
  // and the root pose and translation are written as zero.
  bool normalize = true;
};

struct FrameState {
  int index = 0;  // frame within the split
  Split split = Split::kTrain;
  std::string label;                                 // motion segment
  std::vector<float> pose;                           // J*3 axis-angle
  std::vector<float> trans;                          // 3
  std::vector<float> betas;                          // S (empty for the procedural body)
  std::vector<float> body_vertices;                  // V*3 posed body
  std::vector<std::vector<float>> garment_vertices;  // per garment, V_g*3
  ScanCloud scan;
  double seconds_sim = 0, seconds_scan = 0;  // time spent on this frame
};

// Upper bounds of the synthesis sizes, checked before anything is built (INT32_MAX frames once built
// 2^31 frames of motion in memory first).
constexpr int kMaxSynthFrames = 100000, kMaxSynthScanPoints = 10000000;

// Throws kInvalidArgument naming the field unless every size of `o` is positive and within the bounds
// above (frames, settle_frames, scan points, views, resolution, patches) and fps, garment_resolution
// are finite and positive.
void validate_synth_options(const SynthOptions& o);

class SequenceSynth {
 public:
  // The model must outlive the synthesiser. Throws kInvalidArgument for bad options.
  SequenceSynth(const body::BodyModel& model, const SynthOptions& options);

  // Simulates `split` and calls on_frame for each of its frames in order.
  void run(Split split, const std::function<void(const FrameState&)>& on_frame);

  const Outfit& outfit() const { return outfit_; }
  const SynthOptions& options() const { return options_; }
  const body::BodyModel& model() const { return model_; }
  // The motion of the last run (after run) - its source tells whether BVH was used.
  const Motion& motion() const { return motion_; }

 private:
  const body::BodyModel& model_;
  SynthOptions options_;
  Outfit outfit_;
  Motion motion_;
};

}  // namespace skirt::synth
