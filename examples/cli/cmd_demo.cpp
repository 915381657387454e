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

// What one demo run was asked for (the subcommand's options).
struct DemoArgs {
  std::string out = "report", outfit = "long_dress", preset = "quick", config;
  int train_frames = 64, test_frames = 16, scan_points = 40000;
  std::vector<std::string> methods = {"skirt", "pop"};
};

const char* method_label(const std::string& m) { return m == "skirt" ? "SkiRT" : m == "pop" ? "POP" : m.c_str(); }

std::string frame_name(int f) {
  char name[64];
  std::snprintf(name, sizeof name, "frame_%04d", f);
  return name;
}

// Trains each method on the dataset, saves <out>/<method>.avatar and evaluates it on the test split
// (POP also with adaptive upsampling, the paper's "POP + Adpt. up.", Fig. 5).
void train_and_evaluate(skirt::Context& ctx, const skirt::Dataset& ds, const DemoArgs& a,
                        std::vector<skirt::Avatar>& avatars, std::vector<MethodResult>& results) {
  for (const auto& m : a.methods) {
    skirt::TrainOptions o;
    o.preset = a.preset.c_str();
    o.method = m.c_str();
    if (!a.config.empty()) o.overrides_json = a.config.c_str();
    const std::string ck = a.out + "/checkpoints/" + m;
    make_folder(ck);
    o.checkpoint_dir = ck.c_str();
    ProgressBar bar("train " + m);
    o.progress = progress_to_bar;
    o.user = &bar;
    const double ts = now();
    avatars.push_back(skirt::Avatar::train(ctx, ds, o));
    MethodResult r;
    r.name = m;
    r.label = method_label(m);
    r.train_seconds = now() - ts;
    bar.done("");
    avatars.back().save(a.out + "/" + m + ".avatar");
    skirt::EvaluateOptions eo;
    eo.progress = progress_to_bar;
    ProgressBar ebar("eval " + m);
    eo.user = &ebar;
    r.m = avatars.back().evaluate(ctx, ds, SKIRT_SPLIT_TEST, eo);
    ebar.done("");
    std::printf("%-10s CD %.3f x1e-4 m^2, NML %.3f x1e-1 on %d test frames\n", r.label.c_str(), r.m.cd * 1e4,
                r.m.nml * 10, r.m.frames);
    results.push_back(r);
    if (m != "pop") continue;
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

// The test split's poses and translations, frame after frame.
struct TestPoses {
  int frames = 0;
  size_t J3 = 0;
  std::vector<float> poses, trans;
  std::vector<float> pose_slice(int f, int count) const {
    return {poses.begin() + f * J3, poses.begin() + (f + count) * J3};
  }
  std::vector<float> trans_slice(int f, int count) const {
    return {trans.begin() + size_t(f) * 3, trans.begin() + size_t(f + count) * 3};
  }
};

TestPoses test_poses(const skirt::Dataset& ds, int joints) {
  TestPoses tp;
  tp.frames = ds.frames(SKIRT_SPLIT_TEST);
  tp.J3 = size_t(joints) * 3;
  for (int f = 0; f < tp.frames; ++f) {
    std::vector<float> p, t;
    ds.pose(SKIRT_SPLIT_TEST, f, joints, p, t);
    tp.poses.insert(tp.poses.end(), p.begin(), p.end());
    tp.trans.insert(tp.trans.end(), t.begin(), t.end());
  }
  return tp;
}

struct Views {
  skirt::RenderOptions front, side;
  Views() {
    side.yaw_degrees = 90;
    front.local_spacing = side.local_spacing = 1;
  }
  // <out>/images/<prefix><frame>_{front,side}.png of a point cloud.
  void points(const std::string& out, const std::string& prefix, const std::string& frame, const std::vector<float>& p,
              const std::vector<float>& n) const {
    skirt::render_png(out + "/images/" + prefix + frame + "_front.png", p, n, front);
    skirt::render_png(out + "/images/" + prefix + frame + "_side.png", p, n, side);
  }
};

void render_ground_truth(const skirt::Dataset& ds, const std::string& out, const std::vector<int>& shown,
                         const Views& views) {
  ProgressBar rbar("render gt");
  int rendered = 0;
  for (int f : shown) {
    std::vector<float> gp, gn;
    ds.scan(SKIRT_SPLIT_TEST, f, gp, gn);
    views.points(out, "gt_", frame_name(f), gp, gn);
    rbar.update(double(++rendered) / shown.size(), "ground-truth frame " + std::to_string(f));
  }
  rbar.done("");
}

// Animates every test frame with each avatar: <out>/ply/<method>/frame_XXXX.ply, and for the shown
// frames renders of the points and of their Poisson mesh (also written as PLY).
void animate_test_frames(skirt::Context& ctx, std::vector<skirt::Avatar>& avatars, const DemoArgs& a,
                         const TestPoses& tp, const skirt::Body& body, const std::vector<int>& shown,
                         const Views& views) {
  ProgressBar abar("animate");
  const int T = tp.frames;
  for (size_t i = 0; i < a.methods.size(); ++i) {
    const std::string& m = a.methods[i];
    const std::string dir = a.out + "/ply/" + m;
    make_folder(dir);
    std::vector<float> pts, nrm;
    const int N = avatars[i].num_points();
    for (int f = 0; f < T; ++f) {
      const int chunk = 8, k = f % chunk;  // animated 8 frames per call, for progress
      if (k == 0) {
        const int c = std::min(chunk, T - f);
        avatars[i].animate(ctx, tp.pose_slice(f, c), tp.trans_slice(f, c), c, pts, nrm, &body);
      }
      std::vector<float> fp(pts.begin() + size_t(k) * N * 3, pts.begin() + size_t(k + 1) * N * 3);
      std::vector<float> fn(nrm.begin() + size_t(k) * N * 3, nrm.begin() + size_t(k + 1) * N * 3);
      const std::string name = frame_name(f);
      skirt::write_ply(dir + "/" + name + ".ply", fp, fn);
      if (std::find(shown.begin(), shown.end(), f) != shown.end()) {
        views.points(a.out, m + "_", name, fp, fn);
        const auto mesh = skirt::Mesh::from_points(ctx, fp, fn);
        mesh.write(dir + "/" + name + "_mesh.ply");
        mesh.render_png(a.out + "/images/" + m + "_mesh_" + name + "_front.png", views.front);
        mesh.render_png(a.out + "/images/" + m + "_mesh_" + name + "_side.png", views.side);
      }
      abar.update(double(i * T + f + 1) / (a.methods.size() * T),
                  m + " frame " + std::to_string(f + 1) + "/" + std::to_string(T));
    }
  }
  abar.done(a.out + "/ply");
}

// POP with adaptive upsampling on the shown frames: <out>/images/pop_up_frame_XXXX_*.png.
void render_pop_upsampled(skirt::Context& ctx, skirt::Avatar& pop, const std::string& out, const TestPoses& tp,
                          const skirt::Body& body, const std::vector<int>& shown, const Views& views) {
  ProgressBar ubar("upsample");
  int grown = 0;
  for (int f : shown) {
    std::vector<std::vector<float>> up, un;
    pop.animate_upsampled(ctx, tp.pose_slice(f, 1), tp.trans_slice(f, 1), 1, skirt::UpsampleOptions(), up, un, &body);
    views.points(out, "pop_up_", frame_name(f), up[0], un[0]);
    ubar.update(double(++grown) / shown.size(), "pop_up frame " + std::to_string(f));
  }
  ubar.done("");
}

int run_demo(const DemoArgs& a, const DeviceFlags& flags) {
  const double t0 = now();
  skirt::Context ctx(flags.options());
  const std::string device = ctx.device().device_name;
  make_folder(a.out);
  make_folder(a.out + "/images");
  std::printf("skirt demo: %s, %d train + %d test frames, report in %s/\n", a.outfit.c_str(), a.train_frames,
              a.test_frames, a.out.c_str());

  skirt::SynthOptions so;
  so.outfit = a.outfit.c_str();
  so.train_frames = a.train_frames;
  so.test_frames = a.test_frames;
  so.scan_points = a.scan_points;
  ProgressBar sbar("synth");
  so.progress = progress_to_bar;
  so.user = &sbar;
  auto ds = skirt::Dataset::synthesize(ctx, a.out + "/data", so);
  sbar.done(a.out + "/data");

  std::vector<MethodResult> results;
  std::vector<skirt::Avatar> avatars;
  train_and_evaluate(ctx, ds, a, avatars, results);

  auto body = avatars.front().body();
  const TestPoses tp = test_poses(ds, body.num_joints());
  const int T = tp.frames;
  const std::vector<int> shown = {0, T / 2, T - 1};
  const Views views;
  render_ground_truth(ds, a.out, shown, views);
  animate_test_frames(ctx, avatars, a, tp, body, shown, views);
  for (size_t i = 0; i < a.methods.size(); ++i)
    if (a.methods[i] == "pop") render_pop_upsampled(ctx, avatars[i], a.out, tp, body, shown, views);
  for (auto& r : results) r.mesh = r.name != "pop_up";
  write_metrics_json(a.out, a.outfit, results, ds.frames(SKIRT_SPLIT_TRAIN), T, device);
  write_reports(a.out, a.outfit, results, shown, ds.frames(SKIRT_SPLIT_TRAIN), T, now() - t0, device);
  std::printf("\nreport: %s/report.html (and report.md), %.0f s in all\n", a.out.c_str(), now() - t0);
  return 0;
}

}  // namespace

void add_demo(CLI::App& root, std::function<int()>& run) {
  auto* app = root.add_subcommand("demo", "the main job: synthesise, train SkiRT and POP, animate, evaluate, report");
  static DeviceFlags flags;
  static DemoArgs a;
  flags.add(*app);
  app->add_option("--out", a.out, "report folder (created)");
  app->add_option("--outfit", a.outfit, "short_skirt, long_skirt, long_dress, tshirt_trousers or jacket_trousers");
  app->add_option("--train-frames", a.train_frames, "synthetic training frames");
  app->add_option("--test-frames", a.test_frames, "synthetic test frames (unseen poses)");
  app->add_option("--scan-points", a.scan_points, "points per synthetic scan");
  app->add_option("--preset", a.preset, "quick or paper");
  app->add_option("--methods", a.methods, "methods to compare (skirt, pop, ablation_a, ablation_b, ablation_c)");
  app->add_option("--config", a.config, "JSON string of config overrides applied to every method");
  app->callback([&run] { run = [] { return run_demo(a, flags); }; });
}

}  // namespace cli
