// cmd_outfits.cpp: `skirt outfits`: the outfits an avatar holds.
#include <algorithm>
#include <cstdio>
#include <string>

#include "commands.hpp"

namespace cli {

void add_outfits(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("outfits", "list an avatar's outfits (the selected one marked *)");
  static std::string avatar;
  app->add_option("avatar", avatar, "avatar file")->required();
  app->callback([&run] {
    run = [] {
      auto av = skirt::Avatar::load(avatar);
      const auto names = av.outfits();
      const std::string sel = av.selected_outfit();
      for (const auto& n : names) std::printf("%s%s\n", n.c_str(), n == sel ? " *" : "");
      return 0;
    };
  });
}

}  // namespace cli
