// cmd_train.cpp: `skirt train`: datasets -> an avatar file (one outfit per dataset).
#include <cstdio>
#include <fstream>
#include <sstream>

#include "commands.hpp"

namespace cli {

void add_train(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand(
      "train",
      "train an avatar (SkiRT, POP or an ablation) on the train splits of one or more datasets of one body "
      "(one outfit each: shared networks, one code per outfit)");
  static DeviceFlags flags;
  static std::vector<std::string> paths, names;
  static std::string preset = "quick", method = "skirt", config, ckpt;
  static bool print_config = false, fresh = false;
  flags.add(*app);
  app->add_option("paths", paths, "dataset folder(s), then the output avatar file")->required()->expected(2, -1);
  app->add_option("--names", names,
                  "the outfits' names, one per dataset (default: subject.json's outfit, else the folder's name)")
      ->delimiter(',');
  app->add_option("--preset", preset, "quick (2 CPU cores) or paper (the reference's sizes)")
      ->check(CLI::IsMember({"quick", "paper"}));
  app->add_option("--method", method, "skirt, pop, ablation_a, ablation_b or ablation_c");
  app->add_option("--config", config, "JSON file of config overrides (unknown keys are refused)");
  app->add_option("--checkpoints", ckpt, "checkpoint folder (training resumes from it)");
  app->add_flag("--fresh", fresh, "ignore existing checkpoints");
  app->add_flag("--print-config", print_config, "print the resolved config and exit");
  app->callback([&run] {
    run = [] {
      skirt::TrainOptions o;
      o.preset = preset.c_str();
      o.method = method.c_str();
      std::string overrides;
      if (!config.empty()) {
        std::ifstream f(config);
        if (!f) throw std::runtime_error("cannot read the config file " + config);
        std::stringstream ss;
        ss << f.rdbuf();
        overrides = ss.str();
        o.overrides_json = overrides.c_str();
      }
      if (print_config) {
        std::printf("%s\n", skirt::config_json(o).c_str());
        return 0;
      }
      if (!ckpt.empty()) o.checkpoint_dir = ckpt.c_str();
      o.resume = fresh ? 0 : 1;
      const std::string out = paths.back();
      if (!names.empty() && names.size() + 1 != paths.size())
        throw std::runtime_error("--names needs one name per dataset (" + std::to_string(paths.size() - 1) + ")");
      skirt::Context ctx(flags.options());
      std::vector<skirt::Dataset> ds;
      for (size_t k = 0; k + 1 < paths.size(); ++k) ds.push_back(skirt::Dataset::open(paths[k]));
      std::vector<const skirt::Dataset*> dp;
      for (const auto& d : ds) dp.push_back(&d);
      ProgressBar bar(method);
      o.progress = progress_to_bar;
      o.user = &bar;
      auto av = skirt::Avatar::train(ctx, dp, names, o);
      bar.done("");
      av.save(out);
      std::string list;
      for (const auto& n : av.outfits()) list += (list.empty() ? "" : ", ") + n;
      std::printf("wrote avatar %s (%d points per frame; outfits: %s)\n", out.c_str(), av.num_points(), list.c_str());
      return 0;
    };
  });
}

}  // namespace cli
