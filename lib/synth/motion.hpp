// motion.hpp: motion for the synthetic captures: a built-in procedural cycle (walk, turn, step apart,
// kick) as smooth axis-angle pose sequences for an SMPL-named 24-joint body, and real motion from BVH
// clips (CMU clips in Debian's assimp-testmodels) through body/retarget.hpp, with a fallback to the
// procedural cycle when the clips are missing. Train and test programs use different motions, so the
// test poses are not in training.
//
// World frame: y up, the body faces +z at heading 0, the floor is y = 0 (trans.y lifts the pelvis).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "body/body_model.hpp"

namespace skirt::synth {

enum class MotionKind { kWalk, kTurn, kStepApart, kKick };
enum class Split { kTrain, kTest };

const char* motion_kind_name(MotionKind kind);
const char* split_name(Split split);

// One segment of a procedural program. Every segment starts and ends in the neutral stance (arms down,
// legs straight) through smooth ramps, so consecutive segments join without jumps.
struct MotionSegment {
  MotionKind kind = MotionKind::kWalk;
  float seconds = 2.f;
  float amplitude = 1.f;  // scales the joint angles (1 = a moderate everyday motion)
  float cadence = 1.f;    // stride cycles per second (walk/turn) or repetitions (kick)
  int side = 1;           // +1 = left (turn left / kick with the left leg / step left first), -1 = right
};

// A motion: frames of local axis-angle poses (joint 0 = global orientation) and root translations.
struct Motion {
  int frames = 0;
  int joints = 0;
  float fps = 30.f;
  std::vector<float> poses;        // frames*J*3
  std::vector<float> trans;        // frames*3
  std::vector<std::string> label;  // frames: segment name ("walk", "kick", ...) or "bvh:<clip>"
  std::string source;              // "procedural" or "bvh:<file>,<file>"
};

// The default programs, `frames` long at `fps`, with amplitudes, cadences and sides jittered from the
// seed. Train: walk, turn, step apart, walk. Test: kick (both legs), a turn the other way, a faster walk.
std::vector<MotionSegment> default_program(Split split, int frames, float fps, uint32_t seed);

// Samples a program at `fps` (the total length is the sum of segment lengths, rounded to frames).
// Throws kInvalidArgument when the model lacks the SMPL joint names it drives or fps/segments are bad.
Motion procedural_motion(const body::BodyModel& model, const std::vector<MotionSegment>& program, float fps);

// Where the BVH motion comes from.
struct BvhMotionOptions {
  std::string train_clip = "/usr/share/assimp/models/BVH/01_01.bvh";  // forward jumps, turn around
  std::string test_clip = "/usr/share/assimp/models/BVH/01_03.bvh";   // a different playground clip
  int skip_seconds = 1;                                               // drop the clip's first second
};

// Retargeted BVH motion resampled to `fps`, `frames` long (shorter if the clip is). Returns false (and
// leaves *out untouched) when the clip file does not exist, so callers can fall back to the procedural
// cycle; throws for a clip that exists but cannot be read or retargeted.
bool bvh_motion(const body::BodyModel& model, Split split, int frames, float fps, const BvhMotionOptions& options,
                Motion* out);

// The motion a synthetic sequence uses: BVH when `use_bvh` and the clip exists, else the procedural program.
Motion make_motion(const body::BodyModel& model, Split split, int frames, float fps, uint32_t seed, bool use_bvh,
                   const BvhMotionOptions& bvh = {});

// The neutral stance (J*3 axis-angle): rest pose with the arms lowered to the sides. Garments are
// built around the body in this pose, and simulations start from it.
std::vector<float> neutral_pose(const body::BodyModel& model);

// The settling lead-in of the cloth solver: `frames` frames that blend (per-joint slerp) from the
// neutral stance, at the motion's first x/z and floor height, into frame 0 of `motion` and hold it
// for the last 30 %. The last frame equals motion frame 0.
Motion settle_lead_in(const body::BodyModel& model, const Motion& motion, int frames);

// The pelvis height above the floor in the rest pose (minus the lowest rest vertex y).
float floor_offset(const body::BodyModel& model);

}  // namespace skirt::synth
