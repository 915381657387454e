// cmd_eval.cpp: `skirt eval`: metrics of avatars (or the naked body) on a dataset split.
#include <cstdio>

#include "commands.hpp"

namespace cli {

void add_eval(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("eval", "metrics (CD, NML, point uniformity) of avatars on a dataset split");
  static DeviceFlags flags;
  static std::vector<std::string> avatars;
  static std::string data, split = "test", outfit;
  static int up_loops = 0, up_samples = 0;
  static bool regions = false, naked = false;
  flags.add(*app);
  app->add_option("dataset", data, "dataset folder")->required();
  app->add_option("avatars", avatars, "one or more avatar files")->required();
  app->add_option("--split", split, "train or test")->check(CLI::IsMember({"train", "test"}));
  app->add_option("--outfit", outfit, "the outfit of each avatar to evaluate (default: its first)");
  app->add_option("--upsample", up_loops, "also evaluate with adaptive upsampling (loops; 0 = off)")
      ->check(CLI::Range(0, 8));
  app->add_option("--upsample-samples", up_samples,
                  "points the first upsampling loop adds (0: 5000 per 47,911 points, as the reference)")
      ->check(CLI::Range(0, 1000000));
  app->add_flag("--naked", naked, "also a row for the posed naked body (the yardstick of clothed avatars)");
  app->add_flag("--regions", regions,
                "also split the metrics by body region (torso, arms, upper/lower legs, head): where the error lives");
  app->callback([&run] {
    run = [] {
      skirt::Context ctx(flags.options());
      auto ds = skirt::Dataset::open(data);
      const auto sp = split == "train" ? SKIRT_SPLIT_TRAIN : SKIRT_SPLIT_TEST;
      std::printf("| avatar | frames | CD (x1e-4 m^2) | NML (x1e-1) | kNN radius mean (mm) | radius std (mm) |\n");
      std::printf("|---|---|---|---|---|---|\n");
      for (const auto& path : avatars) {
        auto av = skirt::Avatar::load(path);
        if (!outfit.empty()) av.select_outfit(outfit);
        skirt::EvaluateOptions eo;
        eo.progress = progress_to_bar;
        ProgressBar bar("eval");
        eo.user = &bar;
        const auto m = av.evaluate(ctx, ds, sp, eo);
        bar.done(path);
        std::printf("| %s | %d | %.3f | %.3f | %.2f | %.2f |\n", path.c_str(), m.frames, m.cd * 1e4, m.nml * 10,
                    m.radius_mean * 1e3, m.radius_std * 1e3);
        if (up_loops > 0) {
          skirt::UpsampleOptions uo;
          uo.loops = up_loops;
          uo.samples = up_samples;
          ProgressBar ubar("eval up");
          eo.user = &ubar;
          eo.upsample = &uo;
          const auto u = av.evaluate(ctx, ds, sp, eo);
          ubar.done(path + " + adpt. up.");
          std::printf("| %s + adpt. up. | %d | %.3f | %.3f | %.2f | %.2f |\n", path.c_str(), u.frames, u.cd * 1e4,
                      u.nml * 10, u.radius_mean * 1e3, u.radius_std * 1e3);
        }
      }
      if (naked) {
        const auto m = skirt::evaluate_naked_body(ctx, ds, sp);
        std::printf("| naked body | %d | %.3f | %.3f | - | - |\n", m.frames, m.cd * 1e4, m.nml * 10);
      }
      if (regions) {
        std::printf(
            "\n| avatar | region | scan points | predicted points | s2m (x1e-4) | m2s (x1e-4) | NML (x1e-1) "
            "| share of CD |\n|---|---|---|---|---|---|---|---|\n");
        for (const auto& path : avatars) {
          auto av = skirt::Avatar::load(path);
          if (!outfit.empty()) av.select_outfit(outfit);
          const auto r = av.evaluate_regions(ctx, ds, sp);
          for (int k = 0; k < SKIRT_REGION_COUNT; ++k)
            std::printf("| %s | %s | %lld | %lld | %.3f | %.3f | %.3f | %.1f %% |\n", path.c_str(),
                        skirt_region_name(k), static_cast<long long>(r.scan_points[k]),
                        static_cast<long long>(r.pred_points[k]), r.s2m[k] * 1e4, r.m2s[k] * 1e4, r.region_nml[k] * 10,
                        r.cd_share[k] * 100);
        }
      }
      return 0;
    };
  });
}

}  // namespace cli
