// cmd_synth.cpp: `skirt synth`: make a synthetic dataset folder (the procedural body in a simulated outfit).
#include <cstdio>

#include "commands.hpp"

namespace cli {

void add_synth(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("synth", "synthesise a dataset: the procedural body in a simulated outfit");
  static DeviceFlags flags;
  static std::string out, outfit = "long_dress";
  static skirt::SynthOptions o;
  static bool raw = false, no_bvh = false;
  flags.add(*app);
  app->add_option("folder", out, "output dataset folder")->required();
  app->add_option("--outfit", outfit, "short_skirt, long_skirt, long_dress, tshirt_trousers or jacket_trousers");
  app->add_option("--train-frames", o.train_frames, "frames in the train split");
  app->add_option("--test-frames", o.test_frames, "frames in the test split (unseen poses)");
  app->add_option("--scan-points", o.scan_points, "points per scan");
  app->add_option("--seed", o.seed, "random seed (everything is deterministic from it)");
  app->add_flag("--raw-scan", raw, "cut scanner-like holes (regions no viewpoint sees, missing patches)");
  app->add_flag("--no-bvh", no_bvh, "use the built-in procedural motion instead of CMU mocap");
  app->callback([&run] {
    run = [] {
      skirt::Context ctx(flags.options());
      o.outfit = outfit.c_str();
      o.raw_scan = raw ? 1 : 0;
      o.use_bvh = no_bvh ? 0 : 1;
      ProgressBar bar("synth");
      o.progress = progress_to_bar;
      o.user = &bar;
      auto ds = skirt::Dataset::synthesize(ctx, out, o);
      bar.done("");
      std::printf("dataset %s: %d train and %d test frames\n", out.c_str(), ds.frames(SKIRT_SPLIT_TRAIN),
                  ds.frames(SKIRT_SPLIT_TEST));
      return 0;
    };
  });
}

}  // namespace cli
