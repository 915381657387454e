// synth_capture.hpp: a synthetic capture for the model tests: the procedural body in one outfit,
// `frames` training frames and, on request, every 4th frame of the test split (unseen poses) with the
// posed naked body of each (the yardstick of held-out metrics).
#pragma once

#include <string>
#include <vector>

#include "body/body_model.hpp"
#include "model/capture.hpp"
#include "synth/sequence.hpp"

namespace skirt::test {

struct SynthCapture {
  model::Capture train;
  std::vector<model::CaptureFrame> test;        // held-out poses (with_test only)
  std::vector<std::vector<float>> test_bodies;  // the posed naked body of each
};

inline SynthCapture synth_capture(const body::BodyModel& body, synth::OutfitKind kind, int frames, int points,
                                  bool with_test) {
  synth::SynthOptions so;
  so.outfit = kind;
  so.frames = frames;
  so.scan.points = points;
  so.settle_frames = 10;
  synth::SequenceSynth sy(body, so);
  SynthCapture d;
  d.train.body = body;
  for (const auto split : {synth::Split::kTrain, synth::Split::kTest}) {
    if (split == synth::Split::kTest && !with_test) break;
    sy.run(split, [&](const synth::FrameState& st) {
      model::CaptureFrame f;
      f.name = "f" + std::to_string(st.index);
      f.scan_points = st.scan.points;
      f.scan_normals = st.scan.normals;
      f.pose = st.pose;
      f.trans = st.trans;
      if (split == synth::Split::kTrain) {
        d.train.frames.push_back(f);
      } else if (st.index % 4 == 0) {
        d.test.push_back(f);
        d.test_bodies.push_back(st.body_vertices);
      }
    });
  }
  return d;
}

}  // namespace skirt::test
