// retarget.hpp: real motion for the body: BVH clips (e.g. the CMU clips in Debian's assimp-testmodels)
// retargeted to a BodyModel with SMPL joint names, and pose-sequence files.
//
// Joint map (model joint <- first BVH joint found among the candidates, CMU/cgspeed names first):
//   pelvis<-Hips  left_hip<-LeftUpLeg  right_hip<-RightUpLeg  spine1<-LowerBack  left_knee<-LeftLeg
//   right_knee<-RightLeg  spine2<-Spine  left_ankle<-LeftFoot  right_ankle<-RightFoot  spine3<-Spine1
//   left_foot<-LeftToeBase  right_foot<-RightToeBase  neck<-Neck  left_collar<-LeftShoulder
//   right_collar<-RightShoulder  head<-Head  left_shoulder<-LeftArm  right_shoulder<-RightArm
//   left_elbow<-LeftForeArm  right_elbow<-RightForeArm  left_wrist<-LeftHand  right_wrist<-RightHand
//   left_hand<-LeftFingerBase  right_hand<-RightFingerBase
// (see cmu_joint_map() for the alternates, e.g. MotionBuilder's Ab/Chest/LeftCollar/LeftShoulder(= upper
// arm)/LeftElbow/LeftWrist/LeftHip/LeftKnee/LeftAnkle/LeftToes as in Boxing_Toes.bvh: a collar prefers
// "LeftCollar" and takes CMU's "LeftShoulder" only when there is none; each BVH joint maps at most once;
// a "prefix:" such as "mixamorig:" is ignored). CMU's extra joints (LHipJoint, RHipJoint, Neck1,
// thumbs) need no entry: their rotations are part of the world rotations of the mapped joints below them.
//
// Method. In each skeleton's rest pose, joint j's bones point to its children: model d_m(j→c) =
// J_c − J_j, BVH d_b = P(b(c)) − P(b(j)) (a zero-length BVH bone, e.g. Hips→LowerBack, is extended to
// the first descendant that is not at the same place). The rest offset Q_j is the rotation that best
// maps the model's child directions onto the BVH's (Kabsch; the minimal rotation for one child; the
// parent's Q for a leaf). Per frame, with W_b the BVH world rotations, the model's world rotations are
// W_j = W_b(b(j)) · Q_j (an unmapped joint follows its parent), so every model bone points where its
// BVH bone points; local poses are W_parent^T · W_j as axis-angle (joint 0: W_0). The root moves with
// the BVH's Hips: pelvis(f) = s · (P_hips(f) − P_hips(first frame) on x/z) with s = model height /
// BVH height (y-extents of the mapped joints in the rest poses); with `ground` y is then shifted so the
// soles touch y = 0 at the clip's lowest moment. The BVH's world frame is kept (y up is
// assumed, as CMU's). An intermediate BVH joint (CMU's Neck1) bends the BVH chord of a model bone;
// a per-frame correction rotation (minimal, or Kabsch for several children) re-aims W_j at the chords,
// keeping the BVH twist.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "body/body_model.hpp"
#include "body/posing.hpp"
#include "io/bvh.hpp"

namespace skirt::body {

// A motion for one body: local axis-angle poses and root translations.
// File (.npz, written by write_pose_sequence):
//   poses       float32 (F, J*3)  axis-angle per joint, model joint order (joint 0 = global orientation)
//   trans       float32 (F, 3)    global translation (posing.hpp: added to every A_j)
//   frame_time  float32 ()        seconds per frame (on read, AMASS's 'mocap_framerate' also works)
//   parents     int32 (J,)        the model's parents, for a compatibility check (optional on read)
struct PoseSequence {
  int frames = 0;
  int joints = 0;
  float frame_time = 0.f;
  std::vector<float> poses;  // frames*J*3
  std::vector<float> trans;  // frames*3
  std::vector<int> parents;  // J, or empty when unknown

  // Frames [first, first+count) as a PoseBatch (betas as given). Throws kInvalidArgument out of range.
  PoseBatch batch(int first, int count, const std::vector<float>& betas = {}) const;
};

struct RetargetOptions {
  int first_frame = 0;
  int num_frames = -1;    // −1 = to the end
  int stride = 1;         // keep every stride-th frame (frame_time is multiplied accordingly)
  float scale = 0.f;      // BVH units -> model units; 0 = the height ratio
  bool center_xz = true;  // start the root at x = z = 0 (the first kept frame)
  bool ground = true;     // shift y so the clip's lowest joint sits at its rest height above the soles
                          // with the soles at y = 0 (else the BVH's y, scaled)
};

// The model-joint -> BVH-candidates table used by retarget_bvh.
const std::vector<std::pair<std::string, std::vector<std::string>>>& cmu_joint_map();

// Retargets `clip` to `model` (SMPL joint names required for the joints to map; the pelvis must map).
// Throws kInvalidArgument when the root or too few joints map (names which) and kInvalidValue for
// non-finite motion (naming the frame).
PoseSequence retarget_bvh(const io::BvhClip& clip, const BodyModel& model, const RetargetOptions& options = {});

// Indices into clip.joints for each model joint (−1 = unmapped), as retarget_bvh uses them.
std::vector<int> map_bvh_joints(const io::BvhClip& clip, const BodyModel& model);

void write_pose_sequence(const std::string& path, const PoseSequence& sequence);
// Throws kIo / kFormat ("walk.npz: entry 'poses': shape (10, 71), expected (F, J*3)") / kInvalidValue.
PoseSequence read_pose_sequence(const std::string& path);

}  // namespace skirt::body
