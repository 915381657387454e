// cmd_tune.cpp: `skirt tune`: runs CLBlast's tuners for this device at skirt's shapes and stores the
// result in the cache folder, where it wins over the built-in tuning entry.
#include <cstdio>

#include "commands.hpp"

namespace cli {

void add_tune(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("tune", "tune CLBlast's GEMM for this device (minutes) and store the result");
  static DeviceFlags flags;
  static double fraction = 0.02;
  flags.add(*app);
  app->add_option("--fraction", fraction, "share of the Xgemm search space to try (0-1]")->check(CLI::Range(1e-4, 1.0));
  app->callback([&run] {
    run = [] {
      skirt::Context ctx(flags.options());
      std::printf("tuning %s\n", ctx.device().device_name);
      skirt_tune_options o;
      skirt_tune_options_init(&o);
      o.fraction = fraction;
      ProgressBar bar("tune");
      o.user = &bar;
      o.progress = [](const char* stage, double f, const char* msg, void* user) {
        static_cast<ProgressBar*>(user)->update(f, std::string(stage) + ": " + msg);
        return 0;
      };
      ctx.tune(o);
      bar.done("");
      const auto r = ctx.gemm_selftest(50048, 256, 256, 5);
      std::printf("GEMM 50048x256x256 with the tuning now in force: %.1f GFLOP/s\n", r.gflops);
      std::printf("run `skirt info` to see which entry is in use\n");
      return 0;
    };
  });
}

}  // namespace cli
