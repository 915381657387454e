// fuzz_motion.cpp: libFuzzer target for pose-sequence .npz files (body::read_pose_sequence, what
// `skirt animate --motion poses.npz` reads), the input written to a temp file per execution.
#include "body/retarget.hpp"
#include "fuzz_common.hpp"

SKIRT_FUZZ_TARGET(motion) {
  const std::string path = skirt_fuzz::write_temp("poses.npz", data, size);
  skirt_fuzz::guarded([&] {
    const auto q = skirt::body::read_pose_sequence(path);
    if (q.frames > 0) (void)q.batch(0, q.frames);
  });
}
