// cmd_animate.cpp: `skirt animate`: avatar + poses or a BVH clip -> one PLY per frame, optionally
// PNG renders and meshes.
#include <cstdio>
#include <fstream>
#include <sstream>

#include "commands.hpp"

namespace cli {

void add_animate(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("animate", "animate an avatar with new poses: one PLY (and PNG) per frame");
  static DeviceFlags flags;
  static std::string avatar, motion, out, data, outfit;
  static int stride = 1, max_frames = 0, up_loops = 0, up_samples = 0;
  static bool png = false;
  static MeshFlags mesh;
  flags.add(*app);
  mesh.add(*app, true);
  app->add_option("avatar", avatar, "avatar file")->required();
  app->add_option("output", out, "output folder")->required();
  app->add_option("--motion", motion, "BVH clip (retargeted) or pose-sequence .npz");
  app->add_option("--dataset", data, "use the poses of a dataset's test split instead");
  app->add_option("--outfit", outfit, "the avatar's outfit to animate (default: its first)");
  app->add_option("--stride", stride, "keep every N-th motion frame");
  app->add_option("--max-frames", max_frames, "at most this many frames");
  app->add_flag("--png", png, "also render each frame to PNG");
  app->add_option("--upsample", up_loops, "adaptive upsampling loops (paper 4.3; 0 = off)")->check(CLI::Range(0, 8));
  app->add_option("--upsample-samples", up_samples,
                  "points the first upsampling loop adds (0: 5000 per 47,911 points, as the reference)")
      ->check(CLI::Range(0, 1000000));
  app->callback([&run] {
    run = [] {
      if (motion.empty() == data.empty()) throw std::runtime_error("give exactly one of --motion or --dataset");
      skirt::Context ctx(flags.options());
      auto av = skirt::Avatar::load(avatar);
      if (!outfit.empty()) av.select_outfit(outfit);
      auto body = av.body();
      std::vector<float> poses, trans;
      int frames = 0;
      if (!motion.empty()) {
        frames = skirt::load_motion(body, motion, poses, trans, stride, max_frames);
      } else {
        auto ds = skirt::Dataset::open(data);
        const int n = ds.frames(SKIRT_SPLIT_TEST);
        for (int f = 0; f < n && (max_frames <= 0 || frames < max_frames); f += stride, ++frames) {
          std::vector<float> p, t;
          ds.pose(SKIRT_SPLIT_TEST, f, body.num_joints(), p, t);
          poses.insert(poses.end(), p.begin(), p.end());
          trans.insert(trans.end(), t.begin(), t.end());
        }
      }
      make_folder(out);
      ProgressBar bar("animate");
      const int N = av.num_points();
      const int chunk = 8;
      for (int f0 = 0; f0 < frames; f0 += chunk) {
        const int c = std::min(chunk, frames - f0);
        std::vector<float> p(poses.begin() + size_t(f0) * body.num_joints() * 3,
                             poses.begin() + size_t(f0 + c) * body.num_joints() * 3);
        std::vector<float> t(trans.begin() + size_t(f0) * 3, trans.begin() + size_t(f0 + c) * 3);
        std::vector<std::vector<float>> fps(c), fns(c);
        if (up_loops > 0) {
          skirt::UpsampleOptions uo;
          uo.loops = up_loops;
          uo.samples = up_samples;
          uo.seed = static_cast<uint32_t>(f0);  // distinct samples per chunk, reproducible per run
          av.animate_upsampled(ctx, p, t, c, uo, fps, fns);
        } else {
          std::vector<float> pts, nrm;
          av.animate(ctx, p, t, c, pts, nrm);
          for (int k = 0; k < c; ++k) {
            fps[k].assign(pts.begin() + size_t(k) * N * 3, pts.begin() + size_t(k + 1) * N * 3);
            fns[k].assign(nrm.begin() + size_t(k) * N * 3, nrm.begin() + size_t(k + 1) * N * 3);
          }
        }
        for (int k = 0; k < c; ++k) {
          const auto &fp = fps[k], &fn = fns[k];
          char name[64];
          std::snprintf(name, sizeof name, "/frame_%04d", f0 + k);
          skirt::write_ply(out + name + ".ply", fp, fn);
          if (png) skirt::render_png(out + name + ".png", fp, fn);
          if (mesh.enabled) skirt::Mesh::from_points(ctx, fp, fn, mesh.options).write(out + name + "_mesh.ply");
        }
        bar.update(double(f0 + c) / frames, std::to_string(f0 + c) + "/" + std::to_string(frames) + " frames");
      }
      bar.done("");
      std::printf("wrote %d frames of %d points%s%s to %s\n", frames, N, up_loops > 0 ? " (plus upsampled points)" : "",
                  mesh.enabled ? " and a mesh each" : "", out.c_str());
      return 0;
    };
  });
}

}  // namespace cli
