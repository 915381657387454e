// fuzz_smpl.cpp: libFuzzer target for SMPL-family body model .npz files (body::load_smpl_npz: template,
// faces, kinematic tree, dense or sparse regressor, blend shapes, UVs, joint merging), the input
// written to a temp file per execution.
#include "body/smpl_loader.hpp"
#include "fuzz_common.hpp"

SKIRT_FUZZ_TARGET(smpl) {
  const std::string path = skirt_fuzz::write_temp("model.npz", data, size);
  skirt_fuzz::guarded([&] { (void)skirt::body::load_smpl_npz(path); });
}
