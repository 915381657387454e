// fuzz_subject.cpp: libFuzzer target for a dataset folder's subject.json: the input is written as
// subject.json into a scratch folder that also holds one valid frame (frames/{train,test}/frame_0000),
// then synth::open_dataset reads it (listing, body model, splits) and every frame it lists is loaded.
#include <filesystem>

#include "fuzz_common.hpp"
#include "fuzz_dataset_frames.hpp"

SKIRT_FUZZ_TARGET(subject) {
  static const std::string root = [] {
    const std::string r = skirt_fuzz::scratch_dir() + "/dataset";
    skirt::synth::SubjectInfo info;
    skirt::synth::DatasetWriter w(r, info);
    w.add("train", skirt_fuzz::tiny_frame());
    w.add("test", skirt_fuzz::tiny_frame());
    w.finish();
    return r;
  }();
  skirt_fuzz::write_temp("dataset/subject.json", data, size);
  skirt_fuzz::guarded([&] {
    const auto d = skirt::synth::open_dataset(root);
    for (const auto& [split, files] : d.splits)
      for (int i = 0; i < static_cast<int>(files.size()); ++i) (void)skirt::synth::load_frame(d, split, i);
  });
}
