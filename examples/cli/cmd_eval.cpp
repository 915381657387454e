// cmd_eval.cpp: `skirt eval`: metrics of avatars (or the naked body) on a dataset split.
#include <cstdio>

#include "commands.hpp"
#include "report.hpp"

namespace cli {

namespace {
void print(const std::string& s) {
  std::fputs(s.c_str(), stdout);
  std::fflush(stdout);
}
}  // namespace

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
      // Rows are printed as they are measured (a run of several avatars takes minutes).
      const report::Table table(
          {"avatar", "frames", "CD (x1e-4 m^2)", "NML (x1e-1)", "kNN radius mean (mm)", "radius std (mm)"});
      const auto print_row = [&table](const std::string& name, const skirt::Metrics& m, bool radii) {
        print(report::markdown_row(
            table,
            {name, std::to_string(m.frames), report::fixed(m.cd * 1e4, 3), report::fixed(m.nml * 10, 3),
             radii ? report::fixed(m.radius_mean * 1e3, 2) : "-", radii ? report::fixed(m.radius_std * 1e3, 2) : "-"}));
      };
      print(report::markdown_head(table));
      for (const auto& path : avatars) {
        auto av = skirt::Avatar::load(path);
        if (!outfit.empty()) av.select_outfit(outfit);
        skirt::EvaluateOptions eo;
        eo.progress = progress_to_bar;
        ProgressBar bar("eval");
        eo.user = &bar;
        const auto m = av.evaluate(ctx, ds, sp, eo);
        bar.done(path);
        print_row(path, m, true);
        if (up_loops > 0) {
          skirt::UpsampleOptions uo;
          uo.loops = up_loops;
          uo.samples = up_samples;
          ProgressBar ubar("eval up");
          eo.user = &ubar;
          eo.upsample = &uo;
          const auto u = av.evaluate(ctx, ds, sp, eo);
          ubar.done(path + " + adpt. up.");
          print_row(path + " + adpt. up.", u, true);
        }
      }
      if (naked) {
        const auto m = skirt::evaluate_naked_body(ctx, ds, sp);
        print_row("naked body", m, false);
      }
      if (regions) {
        const report::Table by_region({"avatar", "region", "scan points", "predicted points", "s2m (x1e-4)",
                                       "m2s (x1e-4)", "NML (x1e-1)", "share of CD", "weights vs body", "both legs"});
        print("\n" + report::markdown_head(by_region));
        for (const auto& path : avatars) {
          auto av = skirt::Avatar::load(path);
          if (!outfit.empty()) av.select_outfit(outfit);
          const auto r = av.evaluate_regions(ctx, ds, sp);
          for (int k = 0; k < SKIRT_REGION_COUNT; ++k)
            print(report::markdown_row(
                by_region, {path, skirt_region_name(k), std::to_string(static_cast<long long>(r.scan_points[k])),
                            std::to_string(static_cast<long long>(r.pred_points[k])), report::fixed(r.s2m[k] * 1e4, 3),
                            report::fixed(r.m2s[k] * 1e4, 3), report::fixed(r.region_nml[k] * 10, 3),
                            report::fixed(r.cd_share[k] * 100, 1) + " %", report::fixed(r.weight_distance[k], 3),
                            report::fixed(r.leg_blend[k] * 100, 1) + " %"}));
        }
      }
      return 0;
    };
  });
}

}  // namespace cli
