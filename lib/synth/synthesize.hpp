// synthesize.hpp: writes a complete built-in dataset folder (dataset.hpp layout) for one procedural
// subject and outfit: the train and test motions simulated and scanned, with timings.
#pragma once

#include <functional>
#include <string>

#include "body/procedural_body.hpp"
#include "synth/sequence.hpp"

namespace skirt::synth {

struct SynthesizeReport {
  int frames_train = 0, frames_test = 0;
  int body_vertices = 0;
  std::vector<std::string> garments;  // names
  std::vector<int> garment_vertices;  // per garment
  double seconds_total = 0, seconds_sim = 0, seconds_scan = 0, seconds_write = 0;
  int scan_points_min = 0, scan_points_max = 0;
  std::string motion_train, motion_test;  // Motion::source
};

// What a whole dataset adds to the per-sequence options.
struct SynthesizeOptions {
  int test_frames = -1;             // frames of the test split; -1: the same as SynthOptions::frames (train)
  bool store_body_vertices = true;  // add the posed body to every frame's .npz
  // Called after each written frame with (done, total); return false to cancel (throws kCancelled).
  std::function<bool(int done, int total, const std::string& message)> progress;
};

// Builds the procedural body, simulates both splits and writes `root`. Throws like its parts
// (kInvalidArgument, kIo, ...).
SynthesizeReport synthesize_dataset(const std::string& root, const SynthOptions& options,
                                    const body::ProceduralBodyParams& body = {}, const SynthesizeOptions& dataset = {});

}  // namespace skirt::synth
