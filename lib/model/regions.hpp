// regions.hpp: where an avatar's error lives. The paper's metrics (metrics.hpp) split by body region:
// every scan point and every predicted point belongs to the region of the dominant skinning joint of
// its nearest posed body vertex (torso, arms, upper legs, lower legs and feet, head).
// The rows also say how the avatar's skinning weights differ from the body's there (weight_distance,
// leg_blend): the diagnosis of blended trouser legs. s2m is averaged
// over a region's scan points, m2s and NML over its predicted points; `cd_share` is the region's part of
// the whole split's CD, so the shares sum to 1 and show which region a change of CD comes from.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "model/capture.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::model {

class Animator;

enum class Region { kTorso, kArms, kUpperLegs, kLowerLegs, kHead };
constexpr int kRegionCount = 5;
const char* region_name(Region r);  // "torso", "arms", "upper_legs", "lower_legs", "head"
// The region of an SMPL-family joint name (hips: upper legs; knees, ankles, feet: lower legs; shoulders
// to fingers: arms; head, jaw, eyes: head; the rest: torso).
Region region_of_joint(const std::string& joint_name);
// +1 for a joint of the left leg (hip to toes), -1 for the right leg's, 0 for any other joint.
int leg_side(const std::string& joint_name);
// The joint with the largest of J weights spaced `stride` floats apart (1: a vertex's row of a
// vertex-major table; Q: a query's column of a channel-first one); the first of equal maxima.
int dominant_joint(const float* weights, int J, size_t stride = 1);

struct RegionRow {
  long scan_points = 0, pred_points = 0;  // over all frames
  double s2m = 0, m2s = 0, nml = 0;       // means over the region's points (m^2, m^2, L1)
  double cd_share = 0;                    // the region's part of the split's CD
  // The skinning weights the avatar animates its predicted points with, against the body's at the
  // nearest posed body vertex: half the L1 distance per point (0: the body's, 1: disjoint), averaged;
  // and the share of points whose left-leg and right-leg weights (hip, knee, ankle, foot summed) are
  // both at least kLegBlendFloor: points that move with both legs (a skirt's hem should, a trouser leg not).
  double weight_distance = 0, leg_blend = 0;
};
constexpr float kLegBlendFloor = 0.15f;

struct RegionMetrics {
  int frames = 0;
  double cd = 0, nml = 0;  // the whole split (equal to evaluate()'s when frames have equal point counts)
  std::array<RegionRow, kRegionCount> rows;
};

// Animates `animator` at the frames' poses and splits the metrics against their scans by region; the
// regions come from `capture.body` posed with `capture.betas`. Throws kInvalidSize for no frames.
RegionMetrics region_metrics(Runtime& rt, Animator& animator, const Capture& capture);

}  // namespace skirt::model
