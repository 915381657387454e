// fuzz_resynth.cpp: libFuzzer target for ReSynth/CAPE-style frame .npz files (synth::read_resynth_frame:
// key lookup, shapes, value checks), the input written to a temp file per execution.
#include "fuzz_common.hpp"
#include "synth/dataset.hpp"

SKIRT_FUZZ_TARGET(resynth) {
  const std::string path = skirt_fuzz::write_temp("frame.npz", data, size);
  skirt_fuzz::guarded([&] { (void)skirt::synth::read_resynth_frame(path, 0); });
  skirt_fuzz::guarded([&] { (void)skirt::synth::read_resynth_frame(path, 24); });
}
