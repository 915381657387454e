// cmd_fit.cpp: `skirt fit`: a new outfit fitted to one scan, added to an avatar.
#include <algorithm>
#include <cstdio>
#include <string>

#include "commands.hpp"

namespace cli {

void add_fit(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand(
      "fit",
      "fit a new outfit to one posed scan (the networks frozen, only its code optimised) and write the avatar "
      "with the outfit added");
  static DeviceFlags flags;
  static std::string avatar, scan, pose, out, name = "fitted";
  static skirt::FitOptions fo;
  flags.add(*app);
  app->add_option("avatar", avatar, "avatar file")->required();
  app->add_option("scan", scan, "the scan: PLY with x y z nx ny nz per vertex (metres, y up)")->required();
  app->add_option("pose", pose, "its body pose: .npz with poses [J*3], trans [3], betas [S] (a dataset frame's)")
      ->required();
  app->add_option("out", out, "output avatar file")->required();
  app->add_option("--name", name, "the new outfit's name");
  app->add_option("--coarse-steps", fo.coarse_steps, "Adam steps on the coarse code")->check(CLI::Range(0, 100000));
  app->add_option("--fine-steps", fo.fine_steps, "Adam steps on the fine code")->check(CLI::Range(0, 100000));
  app->add_option("--lr", fo.lr, "the codes' learning rate");
  app->callback([&run] {
    run = [] {
      skirt::Context ctx(flags.options());
      auto av = skirt::Avatar::load(avatar);
      ProgressBar bar("fit");
      struct State {
        ProgressBar* bar;
        int coarse, fine;
      } st{&bar, fo.coarse_steps, fo.fine_steps};
      // One bar over both stages, in steps.
      fo.progress = [](const char* stage, double f, const char* msg, void* user) {
        auto* s = static_cast<State*>(user);
        const double total = std::max(1, s->coarse + s->fine);
        const double done = std::string(stage) == "coarse" ? f * s->coarse : s->coarse + f * s->fine;
        s->bar->update(done / total, msg, stage);
        return 0;
      };
      fo.user = &st;
      fo.name = name.c_str();
      av.fit(ctx, scan, pose, fo);
      bar.done("");
      av.save(out);
      std::string list;
      for (const auto& n : av.outfits()) list += (list.empty() ? "" : ", ") + n;
      std::printf("wrote avatar %s with outfit '%s' (outfits: %s)\n", out.c_str(), name.c_str(), list.c_str());
      return 0;
    };
  });
}

}  // namespace cli
