// capture.hpp: what the model trains on, independent of where it came from (our synthetic datasets,
// a user's dataset folder, ReSynth/CAPE-style npz files): a body model and frames of scans with the
// body's pose per frame.
#pragma once

#include <string>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::model {

struct CaptureFrame {
  std::string name;                 // e.g. "frame_0012"
  std::vector<float> scan_points;   // N*3 interleaved, metres
  std::vector<float> scan_normals;  // N*3 unit outward normals
  std::vector<float> pose;          // J*3 axis-angle (joint 0 = global orientation)
  std::vector<float> trans;         // 3 (empty = 0)
};

struct Capture {
  body::BodyModel body;
  std::vector<float> betas;  // shape coefficients for bodies with shapedirs (may be empty)
  std::vector<CaptureFrame> frames;
};

// Checks sizes and finiteness; throws kInvalidSize / kInvalidValue naming the frame.
void validate_capture(const Capture& c, const char* what);

}  // namespace skirt::model
