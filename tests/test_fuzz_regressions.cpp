// test_fuzz_regressions.cpp: every minimised reproducer the fuzz targets found (tests/data/
// fuzz_regressions/<target>/*) runs through the same target code in the ordinary build and must end
// in a clean outcome: parsed, or refused with a skirt::Error that is not kInternal. The targets'
// sources are included with their libFuzzer entry points left out.
#include <filesystem>
#include <functional>
#include <map>

#include "test_support.hpp"

#define SKIRT_FUZZ_NO_MAIN
#include "base/fsutil.hpp"
#include "fuzz/fuzz_avatar.cpp"
#include "fuzz/fuzz_bvh.cpp"
#include "fuzz/fuzz_checkpoint.cpp"
#include "fuzz/fuzz_config.cpp"
#include "fuzz/fuzz_field.cpp"
#include "fuzz/fuzz_motion.cpp"
#include "fuzz/fuzz_npy.cpp"
#include "fuzz/fuzz_npz.cpp"
#include "fuzz/fuzz_obj.cpp"
#include "fuzz/fuzz_ply.cpp"
#include "fuzz/fuzz_png.cpp"
#include "fuzz/fuzz_resynth.cpp"
#include "fuzz/fuzz_smpl.cpp"
#include "fuzz/fuzz_subject.cpp"

namespace fs = std::filesystem;

namespace {

using Run = std::function<void(const uint8_t*, size_t)>;
const std::map<std::string, Run>& targets() {
  static const std::map<std::string, Run> t = {{"avatar", skirt_fuzz::run_avatar},
                                               {"bvh", skirt_fuzz::run_bvh},
                                               {"checkpoint", skirt_fuzz::run_checkpoint},
                                               {"config", skirt_fuzz::run_config},
                                               {"field", skirt_fuzz::run_field},
                                               {"motion", skirt_fuzz::run_motion},
                                               {"npy", skirt_fuzz::run_npy},
                                               {"npz", skirt_fuzz::run_npz},
                                               {"obj", skirt_fuzz::run_obj},
                                               {"ply", skirt_fuzz::run_ply},
                                               {"png", skirt_fuzz::run_png},
                                               {"resynth", skirt_fuzz::run_resynth},
                                               {"body_npz", skirt_fuzz::run_smpl},
                                               {"subject", skirt_fuzz::run_subject}};
  return t;
}

TEST(FuzzRegressions, EveryReproducerEndsCleanly) {
  const fs::path root = fs::path(skirt::test::data_dir()) / "fuzz_regressions";
  ASSERT_TRUE(fs::is_directory(root)) << root;
  skirt_fuzz::bugs_throw() = true;
  int files = 0;
  for (const auto& dir : fs::directory_iterator(root)) {
    if (!dir.is_directory()) continue;
    const auto it = targets().find(dir.path().filename().string());
    ASSERT_NE(it, targets().end()) << "no fuzz target named " << dir.path().filename();
    for (const auto& file : fs::directory_iterator(dir.path())) {
      const auto bytes = skirt::read_file(file.path().string());
      try {
        skirt_fuzz::guarded([&] { it->second(bytes.data(), bytes.size()); });
      } catch (const skirt_fuzz::FuzzBug& b) {
        ADD_FAILURE() << file.path() << ": " << b.message;
      }
      ++files;
    }
  }
  EXPECT_GT(files, 0);
}

// The harness itself: a kInternal error or a foreign exception is a bug, any other skirt::Error is not.
TEST(FuzzRegressions, HarnessTellsBugsFromRefusals) {
  skirt_fuzz::bugs_throw() = true;
  EXPECT_NO_THROW(skirt_fuzz::guarded([] { skirt::fail(skirt::ErrorCode::kFormat, "bad file"); }));
  EXPECT_THROW(skirt_fuzz::guarded([] { skirt::fail(skirt::ErrorCode::kInternal, "oops"); }), skirt_fuzz::FuzzBug);
  EXPECT_THROW(skirt_fuzz::guarded([] { throw std::out_of_range("at"); }), skirt_fuzz::FuzzBug);
  const uint8_t text[] = "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n";
  EXPECT_NO_THROW(skirt_fuzz::guarded([&] { skirt_fuzz::run_ply(text, sizeof(text) - 1); }));
}

}  // namespace
