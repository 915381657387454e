// fuzz_bvh.cpp: libFuzzer target for BVH motion clips: io::parse_bvh, then forward kinematics of the
// first and last frames (what retargeting runs on every clip).
#include "fuzz_common.hpp"
#include "io/bvh.hpp"

SKIRT_FUZZ_TARGET(bvh) {
  skirt_fuzz::guarded([&] {
    const auto clip = skirt::io::parse_bvh(std::string(reinterpret_cast<const char*>(data), size), "fuzz.bvh");
    if (clip.num_frames > 0) {
      (void)skirt::io::forward_kinematics(clip, 0);
      (void)skirt::io::forward_kinematics(clip, clip.num_frames - 1);
    }
  });
}
