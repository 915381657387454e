// capi_motion.cpp: pose sequences from BVH clips (retargeted) or pose-sequence .npz files.
#include <cstring>

#include "body/retarget.hpp"
#include "capi_internal.hpp"
#include "io/bvh.hpp"

using namespace skirt::capi;
using skirt::ErrorCode;

extern "C" SKIRT_API skirt_status skirt_motion_load(const skirt_body* body, const char* path, int32_t stride,
                                                    int32_t max_frames, float* poses, float* trans, size_t capacity,
                                                    int32_t* frames) {
  return guard(nullptr, [&] {
    need_body(body);
    need(path, "path");
    need(frames, "frames");
    if (stride < 1) skirt::fail(ErrorCode::kInvalidArgument, "stride must be >= 1");
    const std::string p(path);
    const bool bvh = p.size() > 4 && (p.substr(p.size() - 4) == ".bvh" || p.substr(p.size() - 4) == ".BVH");
    skirt::body::PoseSequence seq;
    if (bvh) {
      skirt::body::RetargetOptions ro;
      ro.stride = stride;
      ro.num_frames = -1;
      seq = skirt::body::retarget_bvh(skirt::io::read_bvh(p), body->model, ro);
    } else {
      seq = skirt::body::read_pose_sequence(p);
      if (seq.joints != body->model.num_joints)
        skirt::fail(ErrorCode::kInvalidSize, p + ": poses for " + std::to_string(seq.joints) +
                                                 " joints, the body has " + std::to_string(body->model.num_joints));
      if (stride > 1) {
        skirt::body::PoseSequence s2 = seq;
        s2.poses.clear(), s2.trans.clear();
        s2.frames = 0;
        for (int f = 0; f < seq.frames; f += stride, ++s2.frames) {
          s2.poses.insert(s2.poses.end(), seq.poses.begin() + size_t(f) * seq.joints * 3,
                          seq.poses.begin() + size_t(f + 1) * seq.joints * 3);
          s2.trans.insert(s2.trans.end(), seq.trans.begin() + size_t(f) * 3, seq.trans.begin() + size_t(f + 1) * 3);
        }
        seq = std::move(s2);
      }
    }
    const int F = max_frames > 0 ? std::min(max_frames, seq.frames) : seq.frames;
    *frames = F;
    if (poses || trans) {
      const size_t need_floats = size_t(F) * seq.joints * 3;
      if (!poses || !trans)
        skirt::fail(ErrorCode::kInvalidSize, "skirt_motion_load: poses and trans are both needed (or both NULL)");
      need_capacity(capacity, need_floats, "skirt_motion_load: poses hold");
      std::memcpy(poses, seq.poses.data(), need_floats * sizeof(float));
      std::memcpy(trans, seq.trans.data(), size_t(F) * 3 * sizeof(float));
    }
  });
}
