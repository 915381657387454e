// cmd_render.cpp: `skirt render`: points (a PLY) -> a PNG.
#include <cstdio>

#include "commands.hpp"

namespace cli {

void add_render(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("render", "render a point cloud (PLY with normals) to a PNG");
  static std::string in, out;
  static skirt::RenderOptions o;
  static bool lambert = false;
  static int turntable = 0;
  app->add_option("input", in, "PLY point cloud (normals optional) or a dataset folder with --frame")->required();
  app->add_option("output", out, "PNG file (with --turntable N: a prefix, frames <prefix>_00.png...)")->required();
  app->add_option("--width", o.width, "image width");
  app->add_option("--height", o.height, "image height");
  app->add_option("--yaw", o.yaw_degrees, "camera yaw in degrees (0 = front)");
  app->add_option("--turntable", turntable, "render N views around the vertical axis");
  app->add_flag("--lambert", lambert, "Lambert shading instead of normal colours");
  static bool local = false;
  app->add_flag("--local-spacing", local, "splats at each point's own spacing (kNN radius)");
  app->callback([&run] {
    run = [] {
      std::vector<float> pts, nrm;
      skirt::read_ply(in, pts, nrm);
      o.lambert = lambert ? 1 : 0;
      o.local_spacing = local ? 1 : 0;
      if (turntable <= 0) {
        skirt::render_png(out, pts, nrm, o);
        std::printf("wrote %s (%zu points)\n", out.c_str(), pts.size() / 3);
        return 0;
      }
      for (int i = 0; i < turntable; ++i) {
        o.yaw_degrees = 360.f * i / turntable;
        char name[32];
        std::snprintf(name, sizeof name, "_%02d.png", i);
        skirt::render_png(out + name, pts, nrm, o);
      }
      std::printf("wrote %d views %s_00.png ...\n", turntable, out.c_str());
      return 0;
    };
  });
}

}  // namespace cli
