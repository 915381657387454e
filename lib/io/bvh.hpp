// bvh.hpp: Biovision .bvh motion clips (HIERARCHY of ROOT/JOINT/End Site with OFFSET and CHANNELS, then
// MOTION frames) and their forward kinematics. Rotations are in degrees and compose as BVH defines:
// intrinsic, in the listed channel order, so "Zrotation Yrotation Xrotation" gives R = Rz * Ry * Rx acting
// on column vectors. A joint's translation is its OFFSET plus its position channels (usually only the root's).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace skirt::io {

enum BvhChannel : int { kXposition = 0, kYposition, kZposition, kXrotation, kYrotation, kZrotation };

struct BvhJoint {
  std::string name;  // End Sites are named "<parent>_End"
  int parent = -1;   // index into BvhClip::joints (parents come before children); -1 for a root
  float offset[3] = {0, 0, 0};
  std::vector<int> channels;  // BvhChannel values in file order
  int channel_offset = 0;     // column of the first channel in a motion row
  bool end_site = false;
};

struct BvhClip {
  std::vector<BvhJoint> joints;
  int num_frames = 0;
  float frame_time = 0.f;     // seconds per frame
  std::vector<float> motion;  // num_frames x num_channels, row-major
  int num_channels = 0;

  const float* frame(int f) const { return motion.data() + static_cast<size_t>(f) * num_channels; }
  int find_joint(const std::string& name) const;  // -1 if absent
};

// Throws kIo if unreadable and kFormat naming the line for malformed input. Frame rows beyond the declared
// "Frames:" count are ignored, as other readers do (some exporters write one extra row).
BvhClip read_bvh(const std::string& path);
BvhClip parse_bvh(const std::string& text, const std::string& where);

// The joint's local rotation at `frame`: a row-major 3x3 matrix. Throws kInvalidArgument for a bad index.
std::array<float, 9> rotation_matrix(const BvhClip& clip, int frame, int joint);

// World-space rotations (J x row-major 3x3) and positions (J x 3) of every joint at `frame`.
struct BvhPose {
  std::vector<float> rotations;
  std::vector<float> positions;
};
BvhPose forward_kinematics(const BvhClip& clip, int frame);
std::vector<float> global_positions(const BvhClip& clip, int frame);  // forward_kinematics(...).positions

}  // namespace skirt::io
