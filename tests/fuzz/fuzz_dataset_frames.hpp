// fuzz_dataset_frames.hpp: a small valid dataset frame (3 points, the procedural body's 24 joints), as
// seeds and as the frame files the subject.json target's listing can name.
#pragma once

#include "synth/dataset.hpp"

namespace skirt_fuzz {

inline skirt::synth::CaptureFrame tiny_frame() {
  skirt::synth::CaptureFrame f;
  f.points = {0.f, 1.f, 0.f, 0.1f, 1.f, 0.f, 0.f, 1.1f, 0.1f};
  f.normals = {0.f, 0.f, 1.f, 0.f, 1.f, 0.f, 1.f, 0.f, 0.f};
  f.poses.assign(24 * 3, 0.f);
  f.poses[4] = 0.3f;
  f.trans = {0.f, 0.01f, 0.f};
  return f;
}

}  // namespace skirt_fuzz
