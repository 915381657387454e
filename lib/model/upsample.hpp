// upsample.hpp: the paper's point-adaptive upsampling (§4.3, method.md §6), a post-process that adds
// points where the predicted cloud is sparse (a POP skirt "splitting" between the legs):
//   1. per point, its kNN radius d (mean distance to its 4 nearest neighbours) gives
//      z = min((d - mean) / std, 12) and weight 2^(z / 1.5), or 0 where d < mean + 1.5 std;
//   2. per body face, the mean weight of the points on it;
//   3. new surface samples: a face with probability ∝ area × face weight, uniform barycentrics;
//   4. the network runs at the samples and its points are appended (Animator::animate_upsampled).
// Loop l of `loops` draws samples / (l + 1) points, weighting the cloud grown so far.
// The host-side steps live here so they can be tested on their own.
#pragma once

#include <cstdint>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::model {

struct UpsampleOptions {
  int loops = 1;               // 0 disables upsampling
  int samples = 0;             // points the first loop adds; 0: the reference's 5000 per 47,911 points
  uint32_t seed = 0;           // samples are a deterministic function of (seed, frame, loop)
  float threshold_std = 1.5f;  // points below mean + threshold_std·std get weight 0
  float temperature = 1.5f;    // weight 2^(z / temperature)
  float z_max = 12.f;
};

// Validates options (kInvalidArgument): loops in [0, 8], samples in [0, 10^6], positive temperature.
void validate(const UpsampleOptions& o);
// The first loop's sample count for a cloud of base_points (samples, or its automatic value).
int first_loop_samples(int base_points, const UpsampleOptions& o);
// Points an upsampled frame has at most: base + sum over loops of first_loop_samples / (l + 1).
int upsampled_max_points(int base_points, const UpsampleOptions& o);

// Step 1: per-point sampling weights from kNN radii (all zero when the radii have no spread).
std::vector<float> upsample_point_weights(const std::vector<float>& radius, const UpsampleOptions& o);

struct SurfaceSamples {
  std::vector<int> face;    // N
  std::vector<float> bary;  // N*3
};

// Steps 2-3: `count` samples on the canonical body's faces, face probability ∝ area × mean weight of
// the points on it (point_face[i] is the face of point i). Empty when every weight is zero.
SurfaceSamples sample_weighted_faces(const body::BodyModel& body, const std::vector<int>& point_face,
                                     const std::vector<float>& point_weight, int count, uint32_t seed);

}  // namespace skirt::model
