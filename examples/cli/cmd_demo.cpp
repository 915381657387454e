// cmd_demo.cpp: `skirt demo`, the main job on built-in data: synthesise a long-dress sequence, train
// SkiRT and POP with the quick config (POP also with adaptive upsampling, the paper's "POP + Adpt.
// up."), animate the held-out poses, evaluate, and write a report
// folder (HTML + Markdown with the metrics table and PNG renders of prediction against ground truth
// for several frames and both methods, plus a PLY per predicted frame).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>

#include "commands.hpp"
#include "report.hpp"

namespace cli {

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct MethodResult {
  std::string name, label;
  bool mesh = false;  // the report shows a mesh of its predictions (images/<name>_mesh_frame_XXXX_<view>.png)
  skirt::Metrics m;
  double train_seconds = 0;
};

// The report (report.md and report.html from one model): the metrics table, then the renders of the shown
// frames (ground truth, each method and, where it has one, its mesh; front and side views).
void write_reports(const std::string& dir, const std::string& outfit, const std::vector<MethodResult>& res,
                   const std::vector<int>& shown, int train_frames, int test_frames, double total_seconds,
                   const std::string& device) {
  report::Report rep("skirt demo: " + outfit);
  rep.paragraph("Synthetic capture: the procedural body in a simulated " + outfit + ", " +
                std::to_string(train_frames) + " training frames, " + std::to_string(test_frames) +
                " held-out test frames (unseen poses). Device: " + device + ". Total time " +
                std::to_string(int(total_seconds)) + " s.");
  report::Table metrics(
      {"method", "CD (x1e-4 m^2)", "NML (x1e-1)", "kNN radius mean (mm)", "radius std (mm)", "training (s)"});
  for (const auto& r : res)
    metrics.add_row({r.label, report::fixed(r.m.cd * 1e4, 3), report::fixed(r.m.nml * 10, 3),
                     report::fixed(r.m.radius_mean * 1e3, 2), report::fixed(r.m.radius_std * 1e3, 2),
                     report::fixed(r.train_seconds, 0)});
  rep.table(std::move(metrics));
  rep.paragraph(
      "CD is the reference's hybrid Chamfer (s2m + point-to-plane m2s, m^2), NML the normal L1; both averaged over "
      "the test frames. Lower is better.");
  rep.heading(2, "Test frames (front and side views)");
  std::vector<std::string> header = {"frame", "ground truth"};
  for (const auto& r : res) {
    header.push_back(r.label);
    if (r.mesh) header.push_back(r.label + " mesh");
  }
  report::Table frames(header);
  for (int f : shown) {
    for (const char* view : {"front", "side"}) {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%04d_%s.png", f, view);
      std::vector<report::Cell> row = {std::to_string(f) + " " + view,
                                       report::Cell::img(std::string("images/gt_") + name, "gt")};
      for (const auto& r : res) {
        row.push_back(report::Cell::img("images/" + r.name + "_" + name, r.name));
        if (r.mesh) row.push_back(report::Cell::img("images/" + r.name + "_mesh_" + name, r.name + " mesh"));
      }
      frames.add_row(std::move(row));
    }
  }
  rep.table(std::move(frames));
  rep.paragraph(
      "Points are drawn as splats at each point's own spacing (its kNN radius). Meshes: screened Poisson "
      "reconstruction of the predicted points (5 mm grid), `ply/<method>/frame_XXXX_mesh.ply` for the frames shown.");
  rep.paragraph(
      "Predicted point clouds of every test frame: `ply/<method>/frame_XXXX.ply` (binary, normals, coloured by "
      "normal).");
  report::write_files(rep, dir + "/report");
}

// metrics.json: the table as data, for `scripts/table1.sh` and anyone comparing runs.
void write_metrics_json(const std::string& dir, const std::string& outfit, const std::vector<MethodResult>& res,
                        int train_frames, int test_frames, const std::string& device) {
  const std::string tmp = dir + "/metrics.json.tmp";
  {
    std::ofstream js(tmp);
    js << "{\n  \"outfit\": \"" << outfit << "\", \"train_frames\": " << train_frames
       << ", \"test_frames\": " << test_frames << ", \"device\": \"" << device << "\",\n  \"methods\": [";
    char row[512];
    for (size_t i = 0; i < res.size(); ++i) {
      const auto& r = res[i];
      std::snprintf(row, sizeof row,
                    "%s\n    {\"method\": \"%s\", \"cd\": %.9g, \"s2m\": %.9g, \"m2s\": %.9g, \"nml\": %.9g, "
                    "\"radius_mean\": %.9g, \"radius_std\": %.9g, \"train_seconds\": %.1f}",
                    i ? "," : "", r.name.c_str(), r.m.cd, r.m.s2m, r.m.m2s, r.m.nml, r.m.radius_mean, r.m.radius_std,
                    r.train_seconds);
      js << row;
    }
    js << "\n  ]\n}\n";
    if (!js) throw std::runtime_error("cannot write " + tmp);
  }
  std::rename(tmp.c_str(), (dir + "/metrics.json").c_str());
}

}  // namespace

void add_demo(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("demo", "the main job: synthesise, train SkiRT and POP, animate, evaluate, report");
  static DeviceFlags flags;
  static std::string out = "report", outfit = "long_dress", preset = "quick", config;
  static int train_frames = 64, test_frames = 16, scan_points = 40000;
  static std::vector<std::string> methods = {"skirt", "pop"};
  flags.add(*app);
  app->add_option("--out", out, "report folder (created)");
  app->add_option("--outfit", outfit, "short_skirt, long_skirt, long_dress, tshirt_trousers or jacket_trousers");
  app->add_option("--train-frames", train_frames, "synthetic training frames");
  app->add_option("--test-frames", test_frames, "synthetic test frames (unseen poses)");
  app->add_option("--scan-points", scan_points, "points per synthetic scan");
  app->add_option("--preset", preset, "quick or paper");
  app->add_option("--methods", methods, "methods to compare (skirt, pop, ablation_a, ablation_b, ablation_c)");
  app->add_option("--config", config, "JSON string of config overrides applied to every method");
  app->callback([&run] {
    run = [] {
      const double t0 = now();
      skirt::Context ctx(flags.options());
      const std::string device = ctx.device().device_name;
      make_folder(out);
      make_folder(out + "/images");
      std::printf("skirt demo: %s, %d train + %d test frames, report in %s/\n", outfit.c_str(), train_frames,
                  test_frames, out.c_str());

      skirt::SynthOptions so;
      so.outfit = outfit.c_str();
      so.train_frames = train_frames;
      so.test_frames = test_frames;
      so.scan_points = scan_points;
      ProgressBar sbar("synth");
      so.progress = progress_to_bar;
      so.user = &sbar;
      auto ds = skirt::Dataset::synthesize(ctx, out + "/data", so);
      sbar.done(out + "/data");

      std::vector<MethodResult> results;
      std::vector<skirt::Avatar> avatars;
      for (const auto& m : methods) {
        skirt::TrainOptions o;
        o.preset = preset.c_str();
        o.method = m.c_str();
        if (!config.empty()) o.overrides_json = config.c_str();
        const std::string ck = out + "/checkpoints/" + m;
        make_folder(ck);
        o.checkpoint_dir = ck.c_str();
        ProgressBar bar("train " + m);
        o.progress = progress_to_bar;
        o.user = &bar;
        const double ts = now();
        avatars.push_back(skirt::Avatar::train(ctx, ds, o));
        MethodResult r;
        r.name = m;
        r.label = m == "skirt" ? "SkiRT" : m == "pop" ? "POP" : m;
        r.train_seconds = now() - ts;
        bar.done("");
        avatars.back().save(out + "/" + m + ".avatar");
        skirt::EvaluateOptions eo;
        eo.progress = progress_to_bar;
        ProgressBar ebar("eval " + m);
        eo.user = &ebar;
        r.m = avatars.back().evaluate(ctx, ds, SKIRT_SPLIT_TEST, eo);
        ebar.done("");
        std::printf("%-10s CD %.3f x1e-4 m^2, NML %.3f x1e-1 on %d test frames\n", r.label.c_str(), r.m.cd * 1e4,
                    r.m.nml * 10, r.m.frames);
        results.push_back(r);
        if (m == "pop") {  // the paper's "POP + Adpt. up." (Fig. 5): adaptive upsampling as a post-process
          MethodResult u = r;
          u.name = "pop_up";
          u.label = "POP + adpt. up.";
          const skirt::UpsampleOptions uo;
          ProgressBar ubar("eval pop_up");
          eo.user = &ubar;
          eo.upsample = &uo;
          u.m = avatars.back().evaluate(ctx, ds, SKIRT_SPLIT_TEST, eo);
          ubar.done("");
          std::printf("%-10s CD %.3f x1e-4 m^2, NML %.3f x1e-1, kNN radius std %.2f -> %.2f mm\n", u.label.c_str(),
                      u.m.cd * 1e4, u.m.nml * 10, r.m.radius_std * 1e3, u.m.radius_std * 1e3);
          results.push_back(u);
        }
      }

      // Animate the held-out poses: a PLY per frame and method; renders of a few frames.
      const int T = ds.frames(SKIRT_SPLIT_TEST);
      auto body = avatars.front().body();
      std::vector<float> poses, trans;
      for (int f = 0; f < T; ++f) {
        std::vector<float> p, t;
        ds.pose(SKIRT_SPLIT_TEST, f, body.num_joints(), p, t);
        poses.insert(poses.end(), p.begin(), p.end());
        trans.insert(trans.end(), t.begin(), t.end());
      }
      const std::vector<int> shown = {0, T / 2, T - 1};
      skirt::RenderOptions front, side;
      side.yaw_degrees = 90;
      front.local_spacing = side.local_spacing = 1;
      ProgressBar rbar("render gt");
      int rendered = 0;
      for (int f : shown) {
        std::vector<float> gp, gn;
        ds.scan(SKIRT_SPLIT_TEST, f, gp, gn);
        char name[64];
        std::snprintf(name, sizeof name, "frame_%04d", f);
        skirt::render_png(out + "/images/gt_" + name + "_front.png", gp, gn, front);
        skirt::render_png(out + "/images/gt_" + name + "_side.png", gp, gn, side);
        rbar.update(double(++rendered) / shown.size(), "ground-truth frame " + std::to_string(f));
      }
      rbar.done("");
      ProgressBar abar("animate");
      const size_t J3 = size_t(body.num_joints()) * 3;
      for (size_t i = 0; i < methods.size(); ++i) {
        const std::string dir = out + "/ply/" + methods[i];
        make_folder(dir);
        std::vector<float> pts, nrm;
        const int N = avatars[i].num_points();
        for (int f = 0; f < T; ++f) {
          const int chunk = 8, k = f % chunk;  // animated 8 frames per call, for progress
          if (k == 0) {
            const int c = std::min(chunk, T - f);
            const std::vector<float> p(poses.begin() + f * J3, poses.begin() + (f + c) * J3);
            const std::vector<float> t(trans.begin() + size_t(f) * 3, trans.begin() + size_t(f + c) * 3);
            avatars[i].animate(ctx, p, t, c, pts, nrm, &body);
          }
          std::vector<float> fp(pts.begin() + size_t(k) * N * 3, pts.begin() + size_t(k + 1) * N * 3);
          std::vector<float> fn(nrm.begin() + size_t(k) * N * 3, nrm.begin() + size_t(k + 1) * N * 3);
          char name[64];
          std::snprintf(name, sizeof name, "frame_%04d", f);
          skirt::write_ply(dir + "/" + name + ".ply", fp, fn);
          if (f == shown[0] || f == shown[1] || f == shown[2]) {
            skirt::render_png(out + "/images/" + methods[i] + "_" + name + "_front.png", fp, fn, front);
            skirt::render_png(out + "/images/" + methods[i] + "_" + name + "_side.png", fp, fn, side);
            const auto mesh = skirt::Mesh::from_points(ctx, fp, fn);
            mesh.write(dir + "/" + name + "_mesh.ply");
            mesh.render_png(out + "/images/" + methods[i] + "_mesh_" + name + "_front.png", front);
            mesh.render_png(out + "/images/" + methods[i] + "_mesh_" + name + "_side.png", side);
          }
          abar.update(double(i * T + f + 1) / (methods.size() * T),
                      methods[i] + " frame " + std::to_string(f + 1) + "/" + std::to_string(T));
        }
      }
      abar.done(out + "/ply");
      for (size_t i = 0; i < methods.size(); ++i) {
        if (methods[i] != "pop") continue;
        ProgressBar ubar("upsample");
        int grown = 0;
        for (int f : shown) {
          std::vector<float> p(poses.begin() + size_t(f) * body.num_joints() * 3,
                               poses.begin() + size_t(f + 1) * body.num_joints() * 3);
          std::vector<float> t(trans.begin() + size_t(f) * 3, trans.begin() + size_t(f + 1) * 3);
          std::vector<std::vector<float>> up, un;
          avatars[i].animate_upsampled(ctx, p, t, 1, skirt::UpsampleOptions(), up, un, &body);
          char name[64];
          std::snprintf(name, sizeof name, "frame_%04d", f);
          skirt::render_png(out + "/images/pop_up_" + name + "_front.png", up[0], un[0], front);
          skirt::render_png(out + "/images/pop_up_" + name + "_side.png", up[0], un[0], side);
          ubar.update(double(++grown) / shown.size(), "pop_up frame " + std::to_string(f));
        }
        ubar.done("");
      }
      for (auto& r : results) r.mesh = r.name != "pop_up";
      write_metrics_json(out, outfit, results, ds.frames(SKIRT_SPLIT_TRAIN), T, device);
      write_reports(out, outfit, results, shown, ds.frames(SKIRT_SPLIT_TRAIN), T, now() - t0, device);
      std::printf("\nreport: %s/report.html (and report.md), %.0f s in all\n", out.c_str(), now() - t0);
      return 0;
    };
  });
}

}  // namespace cli
