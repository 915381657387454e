// test_model_train.cpp: end-to-end training. On a tiny synthetic capture (the procedural body in a
// tight "garment" 1.5 cm off its skin): both stages run, the loss falls, the avatar round-trips through
// its file bit-exactly, resumed training ends where an uninterrupted one does, damaged or newer files
// are refused, animation at other surface points and adaptive upsampling behave. On synthetic short
// skirts: SkiRT's weights blend both legs where POP's do not, and the quick config learns the skirt
// (held-out CD well below the naked body's); on synthetic trousers its weights keep to each leg under
// the norm L_reproj of both presets (issue 15's fix), where the released code's square blends them.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <numeric>

#include "base/rng.hpp"
#include "body/mesh_normals.hpp"
#include "body/posing.hpp"
#include "body/posmap.hpp"
#include "body/procedural_body.hpp"
#include "geometry/metrics.hpp"
#include "geometry/nn_reference.hpp"
#include "geometry/point_batch.hpp"
#include "model/avatar.hpp"
#include "model/networks.hpp"
#include "model/regions.hpp"
#include "model/subject.hpp"
#include "model/trainer.hpp"
#include "model/upsample.hpp"
#include "runtime/runtime.hpp"
#include "synth/sequence.hpp"
#include "synth_capture.hpp"
#include "test_support.hpp"

using namespace skirt;
using namespace skirt::model;

namespace {

const body::BodyModel& test_body() {
  static const body::BodyModel b = body::make_procedural_body();
  return b;
}

// Poses: a small walk-like swing of hips and knees, and arms down a little.
std::vector<float> pose_of(int i, int J) {
  std::vector<float> p(J * 3, 0.f);
  const float t = 0.7f * i;
  p[1 * 3 + 0] = 0.35f * std::sin(t);   // left hip
  p[2 * 3 + 0] = -0.35f * std::sin(t);  // right hip
  p[4 * 3 + 0] = 0.3f * (1 + std::sin(t + 1));
  p[5 * 3 + 0] = 0.3f * (1 - std::sin(t + 1));
  p[16 * 3 + 2] = -0.5f, p[17 * 3 + 2] = 0.5f;  // shoulders
  return p;
}

// A scan of the posed body pushed 1.5 cm outwards: area-uniform samples with face normals.
CaptureFrame make_frame(int i, int n) {
  const auto& body = test_body();
  body::PoseBatch pb;
  pb.frames = 1;
  pb.poses = pose_of(i, body.num_joints);
  const auto posed = body::pose_cpu(body, pb);
  const auto& v = posed.vertices;
  const auto& f = body.faces;
  const int F = body.num_faces();
  std::vector<double> cdf(F);
  double acc = 0;
  for (int k = 0; k < F; ++k) {
    const float* a = &v[f[3 * k] * 3];
    const float* b = &v[f[3 * k + 1] * 3];
    const float* c = &v[f[3 * k + 2] * 3];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    acc += 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
    cdf[k] = acc;
  }
  Rng g(100 + i);  // portable: the same capture from every compiler and standard library
  auto u = [](Rng& r) { return double(r.uniform()); };
  CaptureFrame fr;
  fr.name = "frame_" + std::to_string(i);
  fr.pose = pb.poses;
  for (int s = 0; s < n; ++s) {
    const int k = int(std::lower_bound(cdf.begin(), cdf.end(), u(g) * acc) - cdf.begin());
    double r1 = u(g), r2 = u(g);
    if (r1 + r2 > 1) r1 = 1 - r1, r2 = 1 - r2;
    const float* a = &v[f[3 * k] * 3];
    const float* b = &v[f[3 * k + 1] * 3];
    const float* c = &v[f[3 * k + 2] * 3];
    double nrm[3] = {(b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]),
                     (b[2] - a[2]) * (c[0] - a[0]) - (b[0] - a[0]) * (c[2] - a[2]),
                     (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])};
    const double l = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]) + 1e-12;
    for (int d = 0; d < 3; ++d) {
      nrm[d] /= l;
      const double p = a[d] + r1 * (b[d] - a[d]) + r2 * (c[d] - a[d]);
      fr.scan_points.push_back(float(p + 0.015 * nrm[d]));
      fr.scan_normals.push_back(float(nrm[d]));
    }
  }
  return fr;
}

ModelConfig tiny_config(const std::string& method, int fine_epochs) {
  nlohmann::json o = {{"batch", 2},
                      {"scan_points", 1500},
                      {"checkpoint_every", 1},
                      {"coarse", {{"query_res", 32}, {"epochs", 3}, {"code_dim", 16}, {"width", 32}}},
                      {"fine",
                       {{"query_res", 32},
                        {"epochs", fine_epochs},
                        {"width", 32},
                        {"unet_nf", 4},
                        {"pose_feat", 8},
                        {"geom_feat", 8},
                        {"geom_map_res", 16},
                        {"lbs_width", 32},
                        {"lbs_warmup_steps", 40}}},
                      {"loss", {{"normal_start_epoch", 2}, {"adaptive_start_epoch", 1}}},
                      {"field", {{"res_xy", 24}, {"res_z", 10}}}};
  return make_config("quick", method, o, "test");
}

Capture tiny_capture(int frames) {
  Capture c;
  c.body = test_body();
  for (int i = 0; i < frames; ++i) c.frames.push_back(make_frame(i, 3000));
  return c;
}

const nlohmann::json kSpec = {{"kind", "procedural"}};

// A synthetic short-skirt capture of `frames` training frames; with `held_out`, every 4th frame of the
// test split (unseen poses) and the posed naked body of each.
Capture synth_short_skirt(int frames, int points, std::vector<CaptureFrame>* held_out = nullptr,
                          std::vector<std::vector<float>>* test_body_vertices = nullptr) {
  test::SynthCapture d =
      test::synth_capture(test_body(), synth::OutfitKind::kShortSkirt, frames, points, held_out != nullptr);
  if (held_out) *held_out = std::move(d.test);
  if (test_body_vertices) *test_body_vertices = std::move(d.test_bodies);
  return std::move(d.train);
}

// A synthetic T-shirt + trousers capture of `frames` training frames.
Capture synth_trousers(int frames, int points) {
  return test::synth_capture(test_body(), synth::OutfitKind::kTshirtTrousers, frames, points, false).train;
}

// Animating at a subset of the avatar's own queries (the path adaptive upsampling takes: coarse
// network, field and LBS network re-evaluated at given surface points) reproduces those points.
void expect_subset_matches(Runtime& rt, const Avatar& av, const std::vector<float>& pose, const std::string& what) {
  Animator own(rt, av, test_body(), 1);
  std::vector<float> p, n;
  own.animate(pose, {}, 1, p, n);
  body::QuerySet sub;
  std::vector<int> idx;
  for (int i = 0; i < own.num_points(); i += 7) idx.push_back(i);
  body::QuerySet all = body::make_query_set(body::rasterize_uv_cpu(test_body(), av.config.fine.query_res));
  for (int i : idx) {
    sub.face.push_back(all.face[i]);
    for (int k = 0; k < 3; ++k) sub.bary.push_back(all.bary[3 * i + k]);
    for (int k = 0; k < 2; ++k) sub.uv.push_back(all.uv[2 * i + k]), sub.uv_grid.push_back(all.uv_grid[2 * i + k]);
    sub.pixel.push_back(all.pixel[i]);
  }
  Animator at(rt, av, test_body(), 1, &sub);
  ASSERT_EQ(at.num_points(), int(idx.size())) << what;
  std::vector<float> ps, ns;
  at.animate(pose, {}, 1, ps, ns);
  double worst = 0, worst_n = 0;
  for (size_t j = 0; j < idx.size(); ++j)
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, double(std::abs(ps[3 * j + c] - p[3 * idx[j] + c])));
      worst_n = std::max(worst_n, double(std::abs(ns[3 * j + c] - n[3 * idx[j] + c])));
    }
  EXPECT_LT(worst, 2e-5) << what;
  EXPECT_LT(worst_n, 2e-4) << what << ": normals";
}

// Trains cfg on cap, saves and reloads the avatar, and checks that animating a subset of its queries
// gives the points and normals of the full set (expect_subset_matches). Returns the reloaded avatar.
Avatar train_round_trip(Runtime& rt, const ModelConfig& cfg, const Capture& cap, const std::string& name,
                        TrainResult* result = nullptr) {
  TrainResult r = train(rt, cfg, cap, kSpec, {});
  EXPECT_TRUE(r.finished) << name;
  const std::string path = test::temp_dir() + "/" + name + ".skirt";
  r.avatar.save(path);
  Avatar back = Avatar::load(path);
  expect_subset_matches(rt, back, pose_of(5, test_body().num_joints), name);
  if (result) *result = std::move(r);
  return back;
}

}  // namespace

TEST(Upsample, PointWeightsFollowTheKnnRadius) {
  UpsampleOptions o;
  // 9 points at radius 1 and one at 10: mean 1.9, std ~2.846; only the outlier passes 1.5 std.
  std::vector<float> r(10, 1.f);
  r[3] = 10.f;
  const auto w = upsample_point_weights(r, o);
  const double mean = 1.9, sd = std::sqrt((9 * 0.81 + 8.1 * 8.1) / 9.0);
  for (int i = 0; i < 10; ++i) {
    if (i == 3)
      EXPECT_NEAR(w[i], std::exp2(((10 - mean) / sd) / 1.5), 1e-4);
    else
      EXPECT_EQ(w[i], 0.f);
  }
  o.z_max = 1.f;  // the clamp
  EXPECT_NEAR(upsample_point_weights(r, o)[3], std::exp2(1 / 1.5), 1e-5);
  EXPECT_EQ(upsample_point_weights(std::vector<float>(5, 2.f), o), std::vector<float>(5, 0.f));  // no spread
  EXPECT_EQ(upsampled_max_points(100, {3, 600}), 100 + 600 + 300 + 200);
  EXPECT_EQ(upsampled_max_points(47911, {1, 0}), 47911 + 5000);  // automatic: the reference's ratio
  EXPECT_EQ(first_loop_samples(4791, {1, 0}), 500);
  EXPECT_THROW(validate(UpsampleOptions{9, 10}), Error);
  EXPECT_THROW(validate(UpsampleOptions{1, -1}), Error);
}

TEST(Upsample, SamplesFollowAreaTimesWeight) {
  const auto& b = test_body();
  // Points on faces 10 (weight 1, twice), 20 (weight 3) and 30 (weight 0): face weights 1, 3, 0.
  const std::vector<int> pf = {10, 10, 20, 30};
  const std::vector<float> pw = {1, 1, 3, 0};
  const int N = 40000;
  const SurfaceSamples s = sample_weighted_faces(b, pf, pw, N, 5);
  ASSERT_EQ(s.face.size(), size_t(N));
  auto area = [&](int f) {
    const float* a = &b.vertices[b.faces[3 * f] * 3];
    const float* c1 = &b.vertices[b.faces[3 * f + 1] * 3];
    const float* c2 = &b.vertices[b.faces[3 * f + 2] * 3];
    const double e1[3] = {c1[0] - a[0], c1[1] - a[1], c1[2] - a[2]}, e2[3] = {c2[0] - a[0], c2[1] - a[1], c2[2] - a[2]};
    const double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
                 z = e1[0] * e2[1] - e1[1] * e2[0];
    return 0.5 * std::sqrt(x * x + y * y + z * z);
  };
  int n10 = 0, n20 = 0;
  for (int i = 0; i < N; ++i) {
    ASSERT_TRUE(s.face[i] == 10 || s.face[i] == 20) << s.face[i];
    n10 += s.face[i] == 10, n20 += s.face[i] == 20;
    float sum = 0;
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(s.bary[3 * i + k], 0.f);
      sum += s.bary[3 * i + k];
    }
    ASSERT_NEAR(sum, 1.f, 1e-5);
  }
  const double p10 = area(10) * 1 / (area(10) * 1 + area(20) * 3);
  EXPECT_NEAR(double(n10) / N, p10, 4 * std::sqrt(p10 * (1 - p10) / N));
  // Barycentrics uniform over the triangle: the mean is the centroid.
  double m1 = 0;
  for (int i = 0; i < N; ++i) m1 += s.bary[3 * i + 1];
  EXPECT_NEAR(m1 / N, 1.0 / 3, 0.01);
  EXPECT_TRUE(sample_weighted_faces(b, pf, {0, 0, 0, 0}, 10, 1).face.empty());
  EXPECT_EQ(sample_weighted_faces(b, pf, pw, 50, 7).face, sample_weighted_faces(b, pf, pw, 50, 7).face);
}

TEST(ModelConfig, PresetsOverridesAndUnknownKeys) {
  const auto q = make_config("quick");
  const auto p = make_config("paper");
  EXPECT_EQ(p.fine.query_res, 256);
  EXPECT_EQ(p.coarse.query_res, 128);
  EXPECT_EQ(p.fine.width, 256);
  EXPECT_LT(q.fine.query_res, p.fine.query_res);
  const auto pop = make_config("quick", "pop");
  EXPECT_EQ(pop.base_points, BasePoints::kBody);
  EXPECT_EQ(pop.lbs_weights, LbsWeights::kBody);
  const auto o = make_config("quick", "skirt", {{"fine", {{"epochs", 7}}}});
  EXPECT_EQ(o.fine.epochs, 7);
  // SkiRT's L_rgl is five times the reference's in both presets (method_json), the other methods keep it
  EXPECT_FLOAT_EQ(q.loss.rgl, 1e4f);
  EXPECT_FLOAT_EQ(p.loss.rgl, 1e4f);
  for (const char* m : {"pop", "ablation_a", "ablation_b", "ablation_c"})
    EXPECT_FLOAT_EQ(make_config("quick", m).loss.rgl, 2e3f) << m;
  EXPECT_FLOAT_EQ(make_config("quick", "skirt", {{"loss", {{"rgl", 2e3}}}}).loss.rgl, 2e3f);  // overrides win
  try {
    make_config("quick", "skirt", {{"fine", {{"epochz", 7}}}}, "my.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("epochs"), std::string::npos) << e.what();  // lists valid keys
  }
  EXPECT_THROW(make_config("huge"), Error);
  EXPECT_THROW(make_config("quick", "nonsense"), Error);
  EXPECT_THROW(make_config("quick", "skirt", {{"fine", {{"posmap_res", 100}}}}), Error);
  const auto rt = config_from_json(to_json(o), "roundtrip");
  EXPECT_EQ(to_json(rt), to_json(o));
}

TEST(ModelTrain, TrainsSavesLoadsAnimates) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(4);
  const ModelConfig cfg = tiny_config("skirt", 4);
  std::vector<double> losses;
  TrainOptions opt;
  opt.progress = [&](const TrainProgress& p) {
    if (p.stage == "fine") losses.push_back(p.loss);
    return true;
  };
  const TrainResult r = train(rt, cfg, cap, kSpec, opt);
  ASSERT_TRUE(r.finished);
  ASSERT_EQ(r.history["fine"].size(), 4u);
  if (std::getenv("SKIRT_TEST_VERBOSE")) std::printf("%s\n", r.history.dump(1).c_str());
  // The fine loss falls from its first epoch to its last.
  EXPECT_LT(r.history["fine"][3]["s2m"].get<double>(), r.history["fine"][0]["s2m"].get<double>());
  EXPECT_FALSE(r.avatar.coarse_points.empty());
  EXPECT_FALSE(r.avatar.w_field.empty());

  const std::string path = test::temp_dir() + "/a.skirt";
  r.avatar.save(path);
  const Avatar back = Avatar::load(path);
  EXPECT_EQ(back.params, r.avatar.params);
  EXPECT_EQ(back.state, r.avatar.state);

  std::vector<float> pa, na, pb, nb;
  const std::vector<float> poses = pose_of(7, test_body().num_joints);
  Animator a1(rt, r.avatar, test_body(), 2), a2(rt, back, test_body(), 2);
  a1.animate(poses, {}, 1, pa, na);
  a2.animate(poses, {}, 1, pb, nb);
  EXPECT_EQ(pa, pb);  // save -> load gives identical outputs
  ASSERT_EQ(pa.size(), size_t(a1.num_points()) * 3);
  for (size_t i = 0; i < na.size(); i += 3)
    ASSERT_NEAR(std::sqrt(na[i] * na[i] + na[i + 1] * na[i + 1] + na[i + 2] * na[i + 2]), 1.0, 1e-4);
  const auto ev = a1.evaluate({make_frame(7, 3000)}, 3000);
  const auto& m = ev.metrics;
  EXPECT_GT(ev.radius_mean, 0);
  if (std::getenv("SKIRT_TEST_VERBOSE")) {
    const auto mt = a1.evaluate({cap.frames[0]}, 3000).metrics;
    std::printf("test cd %g s2m %g m2s %g nml %g | train-frame cd %g s2m %g m2s %g\n", m.cd, m.s2m, m.m2s, m.nml, mt.cd,
                mt.s2m, mt.m2s);
  }
  EXPECT_GT(m.cd, 0);
  EXPECT_LT(m.cd, 4e-2);  // a 4-epoch toy: within ~20 cm RMS of the scan (the demo reaches 2e-3)

  expect_subset_matches(rt, r.avatar, poses, "skirt");

  // Adaptive upsampling: the query-set points come first, unchanged; the samples lie on the cloud.
  UpsampleOptions up;
  up.loops = 2;
  up.samples = 120;
  std::vector<std::vector<float>> up_p, up_n;
  a1.animate_upsampled(poses, {}, 1, up, up_p, up_n);
  ASSERT_EQ(up_p.size(), 1u);
  const size_t base_n = pa.size() / 3, grown = up_p[0].size() / 3;
  EXPECT_GT(grown, base_n);
  EXPECT_LE(grown, size_t(upsampled_max_points(int(base_n), up)));
  EXPECT_EQ(up_n[0].size(), up_p[0].size());
  for (size_t i = 0; i < pa.size(); ++i) ASSERT_EQ(up_p[0][i], pa[i]);
  double far = 0;
  for (size_t j = base_n; j < grown; ++j) {
    double best = 1e30;
    for (size_t i = 0; i < base_n; ++i) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::pow(up_p[0][3 * j + c] - pa[3 * i + c], 2);
      best = std::min(best, d);
    }
    far = std::max(far, std::sqrt(best));
  }
  EXPECT_LT(far, 0.15) << "an upsampled point lies far from the predicted cloud";
  const auto ev_up = a1.evaluate({make_frame(7, 3000)}, 3000, nullptr, nullptr, &up);
  EXPECT_GT(ev_up.metrics.cd, 0);
  EXPECT_LT(ev_up.metrics.cd, 4e-2);
  // The samples go where the cloud is sparse: the sparsest 5 % of the predicted points (largest kNN
  // radius) gain close neighbours, the densest half barely changes.
  const auto r0 = geometry::knn_radius_cpu(pa, 5), r1 = geometry::knn_radius_cpu(up_p[0], 5);
  std::vector<int> order(base_n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int i, int j) { return r0[i] > r0[j]; });
  double sparse0 = 0, sparse1 = 0, dense0 = 0, dense1 = 0;
  const size_t top = std::max<size_t>(1, base_n / 20);
  for (size_t k = 0; k < top; ++k) sparse0 += r0[order[k]], sparse1 += r1[order[k]];
  for (size_t k = base_n / 2; k < base_n; ++k) dense0 += r0[order[k]], dense1 += r1[order[k]];
  std::printf("upsampling: %zu -> %zu points; sparsest 5%% radius %.2f -> %.2f mm, densest half %.2f -> %.2f mm\n",
              base_n, grown, 1e3 * sparse0 / top, 1e3 * sparse1 / top, 2e3 * dense0 / base_n, 2e3 * dense1 / base_n);
  EXPECT_LT(sparse1, 0.7 * sparse0);
  EXPECT_GT(dense1, 0.5 * dense0);

  // NaN poses are refused with a clear status.
  std::vector<float> bad = poses;
  bad[5] = std::nanf("");
  try {
    a1.animate(bad, {}, 1, pa, na);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidValue);
  }
}

TEST(ModelTrain, ResumedEqualsUninterrupted) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(4);
  ModelConfig cfg = tiny_config("skirt", 3);
  cfg.lr_final = 0.3f;  // an annealed rate: the resumed epochs must see the schedule of their own epochs
  TrainOptions full;
  const TrainResult u = train(rt, cfg, cap, kSpec, full);
  TrainOptions part;
  part.checkpoint_dir = test::temp_dir();
  part.stop_after_epochs = 4;  // 3 coarse epochs + 1 fine epoch, then "interrupted"
  const TrainResult first = train(rt, cfg, cap, kSpec, part);
  EXPECT_FALSE(first.finished);
  part.stop_after_epochs = -1;
  const TrainResult r = train(rt, cfg, cap, kSpec, part);
  ASSERT_TRUE(r.finished);
  ASSERT_EQ(r.avatar.params.size(), u.avatar.params.size());
  // Float atomics in the s2m gradient scatter make the last bits order-dependent, so two uninterrupted
  // runs already differ slightly: the resumed run must be as close to the uninterrupted one as that.
  const TrainResult u2 = train(rt, cfg, cap, kSpec, full);
  auto max_diff = [](const std::vector<float>& a, const std::vector<float>& b) {
    double w = 0;
    for (size_t i = 0; i < a.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
    return w;
  };
  const double noise = max_diff(u.avatar.params, u2.avatar.params);
  const double resumed = max_diff(u.avatar.params, r.avatar.params);
  RecordProperty("noise", std::to_string(noise));
  RecordProperty("resumed", std::to_string(resumed));
  // A resume that lost its state (restarting the fine stage, dropping Adam moments or BN statistics)
  // differs by O(0.1); chaotic amplification of the atomics' last bits stays well below this bound.
  // Bit for bit on a deterministic runtime (ctest's test_model_train_exact).
  test::expect_resume_matches(resumed, noise, 2e-2, "parameters");
  // Each epoch trained at its schedule's rate (the history records the factor where it is not 1).
  for (const char* stage : {"coarse", "fine"})
    for (int e = 0; e < 3; ++e) {
      const auto& h = r.history[stage][e];
      EXPECT_FLOAT_EQ(h.value("lr_scale", 1.f), cfg.lr_scale(e, 3)) << stage << " epoch " << e;
    }
  EXPECT_LT(cfg.lr_scale(2, 3), 1.f);
  // The history is carried by the checkpoint: the epochs before the interruption are the first run's.
  ASSERT_EQ(first.history["fine"].size(), 1u);
  EXPECT_EQ(r.history["fine"][0]["loss"], first.history["fine"][0]["loss"]);
  EXPECT_EQ(r.history["coarse"], first.history["coarse"]);
  EXPECT_EQ(r.history["fine"].size(), 3u);
}

TEST(ModelTrain, PopAndAblationsRun) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  for (const std::string m : {"pop", "ablation_a", "ablation_b", "ablation_c"}) {
    const TrainResult r = train(rt, tiny_config(m, 1), cap, kSpec);
    EXPECT_TRUE(r.finished) << m;
    EXPECT_TRUE(r.avatar.coarse_points.empty()) << m;
    std::vector<float> p, n;
    Animator a(rt, r.avatar, test_body(), 1);
    a.animate(pose_of(3, test_body().num_joints), {}, 1, p, n);
    for (float v : p) ASSERT_TRUE(std::isfinite(v)) << m;
    if (m == "pop" || m == "ablation_b") expect_subset_matches(rt, r.avatar, pose_of(3, test_body().num_joints), m);
  }
}

// How those of an avatar's canonical base points that `pick(i, x, Q)` selects ([3][Q] points) move with
// both legs, by their left- and right-leg weights (the first `leg_joints` of hip, knee, ankle summed): the
// share of points where both are >= 0.15, and the mean of the smaller of the two, for the learned weights
// and for the field's at the same points. Fails the calling test when it selects too few points to mean
// anything.
struct LegBlend {
  double share = 0, mean_min = 0, field_mean_min = 0;
};
template <class Pick>
LegBlend leg_blend_where(Runtime& rt, const Avatar& av, int leg_joints, Pick pick, const std::string& what) {
  Animator an(rt, av, test_body(), 1);
  const auto w = an.skinning_weights();
  const auto x = an.base_points();
  const auto& wf = av.w_field;  // empty for POP (body weights)
  const int Q = an.num_points();
  auto smaller_leg = [Q, leg_joints](const std::vector<float>& v, int i) {
    float left = 0, right = 0;  // SMPL order: hips 1 / 2, knees 4 / 5, ankles 7 / 8
    for (int k = 0; k < leg_joints; ++k) left += v[(1 + 3 * k) * Q + i], right += v[(2 + 3 * k) * Q + i];
    return std::min(left, right);
  };
  LegBlend r;
  int n = 0;
  for (int i = 0; i < Q; ++i) {
    if (!pick(i, x, Q)) continue;
    ++n;
    const float m = smaller_leg(w, i);
    r.share += m >= 0.15f;
    r.mean_min += m;
    if (!wf.empty()) r.field_mean_min += smaller_leg(wf, i);
  }
  EXPECT_GT(n, 10) << what;
  if (n) r.share /= n, r.mean_min /= n, r.field_mean_min /= n;
  return r;
}

// The band between the legs: |x| <= 0.12 m, y in [y_lo, y_hi]; hip + knee.
LegBlend leg_blend(Runtime& rt, const Avatar& av, float y_lo, float y_hi, const std::string& what) {
  return leg_blend_where(
      rt, av, 2,
      [&](int i, const std::vector<float>& x, int Q) {
        return std::abs(x[i]) <= 0.12f && x[Q + i] <= y_hi && x[Q + i] >= y_lo;
      },
      what);
}

// A skirt's hem: base points below the crotch (y < y_hi) standing at least `off` (m) from their canonical
// body point b-hat (the Subject's at the avatar's queries, what loss.reproj_offset measures), whichever
// their x; hip + knee + ankle.
LegBlend hem_blend(Runtime& rt, const Avatar& av, const Capture& cap, float y_hi, float off, const std::string& what) {
  const Subject subject(rt, cap.body, cap.betas, av.config);
  const std::vector<float>& b = subject.fine().bhat;  // [3][Q]
  EXPECT_EQ(b.size(), 3 * av.query_face.size()) << what;
  return leg_blend_where(
      rt, av, 3,
      [&](int i, const std::vector<float>& x, int Q) {
        if (b.size() != 3u * Q) return false;
        const double d = std::hypot(x[i] - b[i], x[Q + i] - b[Q + i], x[2 * Q + i] - b[2 * Q + i]);
        return x[Q + i] < y_hi && d >= off;
      },
      what);
}

// The reason SkiRT exists (paper §4.1): on a skirt, points between the legs should blend both legs'
// skinning instead of following one leg. Measured on the canonical base points in the band below
// the crotch.
TEST(ModelTrain, SkirtBlendsBothLegsWherePopIsHardAssigned) {
  Runtime& rt = test::runtime();
  const Capture cap = synth_short_skirt(6, 3000);
  auto blended_share = [&](const std::string& method) {
    ModelConfig cfg = tiny_config(method, 3);
    cfg.coarse.epochs = 8;
    // The tiny coarse shape stays within a few cm of the thighs here, which field.body_near (on in the
    // presets) reads as tight clothing and gives the body's weights; at the quick preset the long skirt
    // keeps blending its lower legs with it (issue 15: 5.0 % of points, POP 0 %). This test is about the
    // learned weights and the field, so it measures them alone.
    cfg.field.body_near = 0.f;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    return leg_blend(rt, r.avatar, -0.40f, -0.12f, method).share;  // inner thighs, below the crotch
  };
  const double skirt = blended_share("skirt"), pop = blended_share("pop");
  RecordProperty("skirt_blended_share", std::to_string(skirt));
  RecordProperty("pop_blended_share", std::to_string(pop));
  std::printf("between-legs band: SkiRT blends both legs at %.1f %% of points, POP at %.1f %%\n", 100 * skirt,
              100 * pop);
  EXPECT_LT(pop, 0.02);    // the body's own weights: each point follows one leg (or the pelvis)
  EXPECT_GT(skirt, 0.10);  // the field-regularised, learned weights blend them
}

// The tiny SkiRT config of the tests that compare learned skinning weights: 30 fine epochs (the losses
// need the steps to move them), a wider LBS network fitted to a finer field first, as in the presets.
ModelConfig weight_learning_config(int coarse_epochs) {
  ModelConfig cfg = tiny_config("skirt", 30);
  cfg.coarse.epochs = coarse_epochs;
  cfg.fine.lbs_width = 128;
  cfg.fine.lbs_warmup_steps = 300;
  cfg.field.res_xy = 32, cfg.field.res_z = 13;
  return cfg;
}

// Prints and records two settings' leg blends (as <name>_mean_min test properties).
void report_blends(const char* where, const char* a_name, const LegBlend& a, const char* b_name, const LegBlend& b) {
  ::testing::Test::RecordProperty(std::string(a_name) + "_mean_min", std::to_string(a.mean_min));
  ::testing::Test::RecordProperty(std::string(b_name) + "_mean_min", std::to_string(b.mean_min));
  std::printf(
      "%s, the smaller leg's weight: %.3f %s, %.3f %s, %.3f in the field (both legs >= 0.15 at %.1f %% / "
      "%.1f %% of points)\n",
      where, a.mean_min, a_name, b.mean_min, b_name, a.field_mean_min, 100 * a.share, 100 * b.share);
}

// Issue 15's trousers fix: L_reproj as the paper's norm (loss.reproj_power 1, both presets) pulls the
// learned weights of a trouser leg back to its own leg, where the field (diffused across the gap between
// the legs) blends them; the released code's squared norm is ~100x weaker at centimetre residuals and
// leaves the inner legs moving with both (quick preset, T-shirt + trousers: 47 % -> 2 % of the inner-knee
// points). SkiRT with each power, on synthetic trousers, from the inner thighs to below the knees. The
// tiny networks need more steps than the other tests' to show it (at 10 fine epochs the two powers
// differ by 15-40 %, at 30 by 2x over four seeds: norm 0.027-0.046, squared 0.050-0.089).
TEST(ModelTrain, TrouserLegsKeepTheirOwnLegUnderTheNormReprojection) {
  Runtime& rt = test::runtime();
  const Capture cap = synth_trousers(6, 3000);
  auto blend = [&](float power) {
    ModelConfig cfg = weight_learning_config(8);
    cfg.loss.reproj_power = power;
    cfg.field.body_near = 0.f, cfg.fine.lbs_prior = 0.f;  // L_reproj alone moves the weights off the field
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    return leg_blend(rt, r.avatar, -0.70f, -0.12f, "reproj_power " + std::to_string(power));
  };
  const LegBlend norm = blend(1.f), squared = blend(2.f);
  report_blends("inner trouser legs", "norm", norm, "squared", squared);
  EXPECT_GT(norm.field_mean_min, 0.1);  // the field does blend the legs there
  // The norm pulls them apart, the square much less. The ratio moves between runs of the same seed (PoCL's
  // work-group scheduling changes the summation order): 0.53-0.65 over six runs, and above 0.7 once in a suite run.
  EXPECT_LT(norm.mean_min, 0.8 * squared.mean_min);
  EXPECT_LT(norm.mean_min, 0.4 * norm.field_mean_min);
}

// Issue 15's default for skirts (both presets): L_reproj only where the coarse point lies within
// loss.reproj_offset (4 cm) of its body point, on the leg queries (loss.reproj_offset_legs). Everywhere, the term pins
// each hem point to the leg its query lies on (the body's weights there), so in unseen strides the hem tore along the
// legs; gated, the hem blends both legs as the field does. SkiRT on a synthetic long skirt, gated (the preset) and not,
// over the base points below the crotch standing more than 4 cm off the body. The coarse stage runs long enough for the
// tiny skirt to stand off the legs; the point-adaptive weights are off because at this size they already drop L_reproj
// at most hem points (sparse ones), which would hide the gate.
TEST(ModelTrain, SkirtHemBlendsTheLegsWhereTheReprojectionIsGated) {
  Runtime& rt = test::runtime();
  const Capture cap = test::synth_capture(test_body(), synth::OutfitKind::kLongSkirt, 6, 3000, false).train;
  auto blend = [&](bool gated) {
    ModelConfig cfg = weight_learning_config(30);
    cfg.field.body_near = 0.f;  // the weights learned from the field, not the body's near the thighs
    cfg.adaptive = AdaptiveMode::kOff;
    EXPECT_FLOAT_EQ(cfg.loss.reproj_offset, 0.04f);  // the preset's
    EXPECT_EQ(cfg.loss.reproj_offset_legs, 1);       // on the leg queries, where the hem's are
    EXPECT_EQ(make_config("paper", "skirt").loss.reproj_offset_legs, 1);
    if (!gated) cfg.loss.reproj_offset = 0.f;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    return hem_blend(rt, r.avatar, cap, -0.12f, 0.04f, gated ? "gated" : "everywhere");
  };
  const LegBlend gated = blend(true), everywhere = blend(false);
  report_blends("long skirt's hem", "gated", gated, "everywhere", everywhere);
  EXPECT_GT(gated.field_mean_min, 0.1);  // the field blends the legs under the skirt
  EXPECT_GT(gated.mean_min, 0.5 * gated.field_mean_min);
  EXPECT_GT(gated.mean_min, 1.5 * everywhere.mean_min);
}

// Issue 15's default for tight clothing (both presets): field.body_near gives the base points that lie
// near the body the body's own weights (on the legs too since session 19: body_near_legs 1) and
// fine.lbs_prior starts the network there, so trouser legs move with their own leg from the start;
// without body_near the prior is the field, which blends the legs across the gap between them.
TEST(ModelTrain, TrouserLegsTakeTheBodysWeightsUnderTheDefaults) {
  Runtime& rt = test::runtime();
  const Capture cap = synth_trousers(6, 3000);
  auto blend = [&](bool body_near) {
    ModelConfig cfg = tiny_config("skirt", 3);
    cfg.coarse.epochs = 8;
    EXPECT_GT(cfg.field.body_near, 0.f);  // the preset's
    EXPECT_EQ(cfg.field.body_near_legs, 1);
    EXPECT_GT(cfg.fine.lbs_prior, 0.f);
    if (!body_near) cfg.field.body_near = 0.f;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    return leg_blend(rt, r.avatar, -0.70f, -0.12f, body_near ? "defaults" : "body_near 0");
  };
  const LegBlend def = blend(true), field = blend(false);
  std::printf("inner trouser legs, the smaller leg's weight: %.3f at the defaults, %.3f without body_near\n",
              def.mean_min, field.mean_min);
  EXPECT_GT(field.mean_min, 0.1);
  EXPECT_LT(def.mean_min, 0.3 * field.mean_min);
}

// fine.lbs_prior: the LBS network corrects the field's weights instead of predicting them from uniform
// ones. With every rate 0 the networks stay at their initialisation, so the weights an Animator reads
// (from the stored field, and from the rebuilt field at other points) are the field's, up to the last
// layer's N(0, 0.02) logits; without the prior they are near uniform.
TEST(ModelTrain, LbsPriorStartsTheWeightsAtTheField) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  auto worst_gap = [&](float prior) {
    ModelConfig cfg = tiny_config("skirt", 1);
    cfg.fine.lbs_prior = prior;
    cfg.fine.lbs_warmup_steps = 0;
    cfg.lr_network = 0.f;
    cfg.lr_codes = 0.f;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    EXPECT_TRUE(r.finished);
    if (prior > 0) expect_subset_matches(rt, r.avatar, pose_of(5, test_body().num_joints), "lbs prior");
    Animator an(rt, r.avatar, test_body(), 1);
    const auto w = an.skinning_weights();
    EXPECT_EQ(w.size(), r.avatar.w_field.size());
    double worst = 0;
    for (size_t i = 0; i < w.size(); ++i) worst = std::max(worst, double(std::abs(w[i] - r.avatar.w_field[i])));
    return worst;
  };
  EXPECT_LT(worst_gap(1e-4f), 0.05);
  EXPECT_GT(worst_gap(0.f), 0.5);
}

// loss.rgl_off_legs: L_rgl's weight at the queries off the legs is rgl times the factor, at the leg queries
// rgl. With every rate 0 the displacements are the same in each run, so the unweighted term is linear in the
// factor: 0 leaves the leg queries' part, 1 the whole, 0.5 halfway. The factor and point-adaptive weights on
// rgl are refused together.
TEST(ModelTrain, RglOffLegsScalesTheRegulariserOffTheLegs) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  auto rgl = [&](float factor, int torso_only = 0) {
    ModelConfig cfg = tiny_config("skirt", 1);
    cfg.lr_network = 0.f, cfg.lr_codes = 0.f;
    cfg.loss.rgl_off_legs = factor;
    cfg.loss.rgl_off_legs_torso = torso_only;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    return r.history["fine"][0]["rgl"].get<double>();
  };
  const double all = rgl(1.f), legs = rgl(0.f), half = rgl(0.5f), twice = rgl(2.f);
  std::printf("L_rgl, unweighted: %.4g every query, %.4g the leg queries' part\n", all, legs);
  EXPECT_GT(legs, 0.05 * all);  // both parts carry displacement
  EXPECT_LT(legs, 0.95 * all);
  EXPECT_NEAR(half, 0.5 * (all + legs), 1e-4 * all);
  EXPECT_NEAR(twice, 2 * all - legs, 1e-4 * all);
  // rgl_off_legs_torso: the factor on the torso's queries only, so at 0 the arms and head still count
  const double no_torso = rgl(0.f, 1), half_torso = rgl(0.5f, 1);
  std::printf("L_rgl, unweighted, without the torso's queries: %.4g\n", no_torso);
  EXPECT_GT(no_torso, legs * 1.01);
  EXPECT_LT(no_torso, all * 0.99);
  EXPECT_NEAR(half_torso, 0.5 * (all + no_torso), 1e-4 * all);
  nlohmann::json over = {{"adaptive", "binary"}, {"adaptive_terms", {"rgl"}}, {"loss", {{"rgl_off_legs", 0.2}}}};
  test::expect_error([&] { make_config("quick", "skirt", over, "o.json"); }, ErrorCode::kInvalidArgument,
                     {"o.json", "rgl_off_legs"});
  EXPECT_FLOAT_EQ(make_config("quick", "pop").loss.rgl_off_legs, 1.f);
  EXPECT_FLOAT_EQ(make_config("quick", "skirt").loss.rgl_off_legs, 0.2f);  // SkiRT's default, both presets
  EXPECT_FLOAT_EQ(make_config("paper", "skirt").loss.rgl_off_legs, 0.2f);
  // SkiRT's default refuses adaptive rgl with a message that says how; with the factor at 1 they combine.
  const nlohmann::json adaptive_rgl = {{"adaptive_terms", {"lbs", "reproj", "rgl"}}};
  test::expect_error([&] { make_config("quick", "skirt", adaptive_rgl, "a.json"); }, ErrorCode::kInvalidArgument,
                     {"a.json", "set rgl_off_legs to 1"});
  nlohmann::json with_one = adaptive_rgl;
  with_one["loss"] = {{"rgl_off_legs", 1}};
  EXPECT_TRUE(make_config("quick", "skirt", with_one).adaptive_on("rgl"));
}

// fine.lbs_pin: the LBS network's logits scaled by each point's freedom (lbs_freedom), so where
// field.body_near gives a point the body's own weights (a tight waistband) training leaves them there,
// while the hem, free, learns its own. A long skirt trained with the pin and without: at the pinned points
// the Animator's weights stay at the prior (the body's, up to the prior's 1e-4 floor) with the pin and
// move without it; the free points move in both. Animating at a subset of the points (the field and the
// freedom rebuilt there) reproduces the pinned avatar's points.
TEST(ModelTrain, LbsPinKeepsTheBodysWeightsWhereTheClothingIsTight) {
  Runtime& rt = test::runtime();
  const Capture cap = test::synth_capture(test_body(), synth::OutfitKind::kLongSkirt, 4, 3000, false).train;
  struct Gaps {
    double pinned_max = 0, free_mean = 0;
    int pinned = 0, free = 0;
  };
  auto gaps = [&](bool pin) {
    ModelConfig cfg = tiny_config("skirt", 4);
    cfg.coarse.epochs = 30;               // long enough for the tiny skirt to stand off the legs
    EXPECT_GT(cfg.field.body_near, 0.f);  // the presets'
    EXPECT_GT(cfg.fine.lbs_prior, 0.f);
    EXPECT_EQ(cfg.fine.lbs_pin, 1);  // the presets' since session 18
    cfg.fine.lbs_pin = pin;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    EXPECT_TRUE(r.finished);
    EXPECT_EQ(r.avatar.config.fine.lbs_pin, int(pin));  // stored with the avatar
    if (pin) expect_subset_matches(rt, r.avatar, pose_of(5, test_body().num_joints), "lbs pin");
    const Subject subject(rt, cap.body, cap.betas, r.avatar.config);
    const Buffer base = Buffer::from(rt, r.avatar.coarse_points);
    Buffer m, m_field, w_field;
    lbs_freedom(rt, r.avatar.config, subject.fine(), base, m);
    // query_field's freedom, from the same share as its weights, is lbs_freedom's
    query_field(rt, build_field(rt, cap.body, r.avatar.config), r.avatar.config, subject.fine(), base, w_field,
                &m_field);
    EXPECT_EQ(m_field.to_vector(rt), m.to_vector(rt));
    EXPECT_EQ(w_field.to_vector(rt), r.avatar.w_field);  // the trainer's weights, rebuilt
    const std::vector<float> freedom = m.to_vector(rt), w = Animator(rt, r.avatar, test_body(), 1).skinning_weights();
    const size_t Q = freedom.size(), J = w.size() / Q;
    EXPECT_EQ(w.size(), r.avatar.w_field.size());
    Gaps g;
    const float floor = r.avatar.config.fine.lbs_prior;
    for (size_t i = 0; i < Q; ++i) {
      double sum = 0, gap = 0;  // the prior's weights are softmax(log max(w_field, floor))
      for (size_t j = 0; j < J; ++j) sum += std::max(r.avatar.w_field[j * Q + i], floor);
      for (size_t j = 0; j < J; ++j)  // half the L1 distance to them
        gap += 0.5 * std::abs(w[j * Q + i] - std::max(r.avatar.w_field[j * Q + i], floor) / sum);
      if (freedom[i] == 0.f) g.pinned_max = std::max(g.pinned_max, gap), ++g.pinned;
      if (freedom[i] > 0.5f) g.free_mean += gap, ++g.free;
    }
    if (g.free) g.free_mean /= g.free;
    return g;
  };
  const Gaps pinned = gaps(true), loose = gaps(false);
  std::printf(
      "pinned points (%d): largest gap to the prior %.5f with the pin, %.4f without; free points (%d): "
      "mean gap %.4f with the pin, %.4f without\n",
      pinned.pinned, pinned.pinned_max, loose.pinned_max, pinned.free, pinned.free_mean, loose.free_mean);
  ASSERT_GT(pinned.pinned, 100);  // the waist and upper body lie on the body
  ASSERT_GT(pinned.free, 10);     // the hem stands off it (freedom > 0.5)
  EXPECT_EQ(make_config("paper", "skirt").fine.lbs_pin, 1);
  EXPECT_LT(pinned.pinned_max, 1e-4);  // float rounding of the prior's softmax
  EXPECT_GT(loose.pinned_max, 1e-3);
  EXPECT_GT(pinned.free_mean, 5e-4);  // the free points' weights are still learned
}

// fine.lbs_warmup_steps: before the fine stage the LBS network is fitted to the field's weights (bound to
// one frame: every frame's inputs are the same). With the fine stage's rates at 0 the Animator's weights
// are the warm-up's: near the field with it, far without.
TEST(ModelTrain, LbsWarmUpFitsTheNetworkToTheField) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(4);
  auto mean_gap = [&](int steps, double* rmse) {
    ModelConfig cfg = tiny_config("skirt", 1);
    cfg.fine.lbs_warmup_steps = steps;
    cfg.fine.lbs_prior = 0.f;  // the reference's network (with the prior it starts at the field)
    cfg.lr_network = 0.f;
    cfg.lr_codes = 0.f;
    const TrainResult r = train(rt, cfg, cap, kSpec, {});
    EXPECT_TRUE(r.finished);
    if (rmse) *rmse = r.history.value("lbs_warmup_rmse", -1.0);
    const auto w = Animator(rt, r.avatar, test_body(), 1).skinning_weights();
    EXPECT_EQ(w.size(), r.avatar.w_field.size());
    double sum = 0;
    for (size_t i = 0; i < w.size(); ++i) sum += std::abs(w[i] - r.avatar.w_field[i]);
    return sum / double(w.size());
  };
  double rmse = -1;
  const double fitted = mean_gap(300, &rmse), cold = mean_gap(0, nullptr);
  std::printf("mean |w - w_field|: %.4f after the warm-up (RMSE %.4f), %.4f without\n", fitted, rmse, cold);
  EXPECT_GT(rmse, 0.0);
  EXPECT_LT(fitted, 0.5 * cold);  // 0.33 when written
}

// fine.lbs_body_point: the LBS network reads the canonical body point b-hat (3-D, the paper) instead of
// the query's UV. It trains, the key survives save -> load, animating at a subset of the points (queries
// built anew) reproduces them, and the weights differ from the UV network's at the same seed.
TEST(ModelTrain, LbsNetworkOnTheBodyPoint) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  auto weights = [&](int body_point) {
    ModelConfig cfg = tiny_config("skirt", 2);
    cfg.fine.lbs_body_point = body_point;
    cfg.fine.lbs_pin = 0;  // the capture is tight: pinned, every point's weights would be the prior's
    const Avatar back = train_round_trip(rt, cfg, cap, "body_point" + std::to_string(body_point));
    EXPECT_EQ(back.config.fine.lbs_body_point, body_point);
    return Animator(rt, back, test_body(), 1).skinning_weights();
  };
  const auto uv = weights(0), bp = weights(1);
  ASSERT_EQ(uv.size(), bp.size());
  double diff = 0;
  for (size_t i = 0; i < uv.size(); ++i) diff = std::max(diff, double(std::abs(uv[i] - bp[i])));
  EXPECT_GT(diff, 1e-3);
}

// fine.coarse_normal: the decoder reads the coarse shape's normals (1: instead of the template's, 2:
// besides them, 3: the template's near the body, the coarse ones far from it), in training, in the Animator on its own
// queries and on other surface points (from the coarse network, the same normals).
TEST(ModelTrain, FineDecoderReadsTheCoarseNormals) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  ModelConfig cfg = tiny_config("skirt", 2);
  // The presets' default since session 15 is 3; 0 is the released code's template normal.
  EXPECT_EQ(make_config("quick", "skirt").fine.coarse_normal, 3);
  EXPECT_EQ(make_config("paper", "skirt").fine.coarse_normal, 3);
  cfg.fine.coarse_normal = 0;
  const TrainResult r0 = train(rt, cfg, cap, kSpec, {});
  const auto pose = pose_of(5, test_body().num_joints);
  for (int mode : {1, 2, 3}) {
    cfg.fine.coarse_normal = mode;
    ASSERT_TRUE(cfg.coarse_normal_input());
    TrainResult r;
    const Avatar back = train_round_trip(rt, cfg, cap, "coarse_normal" + std::to_string(mode), &r);
    EXPECT_EQ(back.config.fine.coarse_normal, mode);
    // Training with the coarse normals learns other networks than training without them.
    EXPECT_NE(r0.avatar.params, r.avatar.params);
    // Mode 2 has 3 more input channels (the template-only config does not fit its networks); mode 3's
    // coarse points all lie within kCoarseNormalNear after 2 epochs (its blend is checked below).
    if (mode != 1) continue;
    // The same networks fed the template normals predict other normals: the input is read.
    Avatar tmpl = back;
    tmpl.config.fine.coarse_normal = 0;
    std::vector<float> p1, n1, p0, n0;
    Animator(rt, back, test_body(), 1).animate(pose, {}, 1, p1, n1);
    Animator(rt, tmpl, test_body(), 1).animate(pose, {}, 1, p0, n0);
    double diff = 0;
    for (size_t i = 0; i < n1.size(); ++i) diff = std::max(diff, double(std::abs(n1[i] - n0[i])));
    EXPECT_GT(diff, 1e-3);
  }
  // Mode 3's blend: unit normals; the template's where every coarse point is "near", the head's where none is.
  const Subject subject(rt, test_body(), {}, cfg);
  const QueryData& q = subject.fine();
  CoarseNet cn(cfg);
  cn.allocate(rt);
  cn.bind(rt, q, 1);
  const auto head = cn.canonical_shape(rt, q, cfg.transf_scaling, true).normals;
  const auto tpl = cn.canonical_shape(rt, q, 1.f, true, 1e6f).normals;
  const auto mid = cn.canonical_shape(rt, q, cfg.transf_scaling, true, kCoarseNormalNear).normals;
  double to_tpl = 0, head_to_tpl = 0;
  for (int i = 0; i < q.Q; ++i) {
    double len = 0;
    for (int c = 0; c < 3; ++c) {
      const size_t k = size_t(c) * q.Q + i;
      len += double(mid[k]) * mid[k];
      to_tpl = std::max(to_tpl, double(std::abs(tpl[k] - q.tnrm[k])));
      head_to_tpl = std::max(head_to_tpl, double(std::abs(head[k] - q.tnrm[k])));
    }
    ASSERT_NEAR(len, 1.0, 1e-5) << i;
  }
  EXPECT_LT(to_tpl, 1e-5);       // the template normals are unit already
  EXPECT_GT(head_to_tpl, 0.05);  // an untrained head is not the template

  // POP has no coarse shape: the key is inert there.
  ModelConfig pop = tiny_config("pop", 2);
  pop.fine.coarse_normal = 1;
  EXPECT_FALSE(pop.coarse_normal_input());
}

// fine.base_near: each coarse offset from the body point faded to 0 within d, kept beyond 2 d, o (o / d - 1)
// between, along the same direction (body_near_blend on the points); the normals do not change; training
// stores the faded base.
TEST(ModelTrain, BaseNearFadesTheCoarseOffsets) {
  Runtime& rt = test::runtime();
  const Capture cap = tiny_capture(2);
  ModelConfig cfg = tiny_config("skirt", 2);
  cfg.fine.coarse_normal = 3;  // the normals' own gate is on, and must not see the fade
  const Subject subject(rt, test_body(), {}, cfg);
  const QueryData& q = subject.fine();
  CoarseNet cn(cfg);
  cn.allocate(rt);
  cn.bind(rt, q, 1);
  const auto full = cn.canonical_shape(rt, q, cfg.transf_scaling, true, kCoarseNormalNear);
  std::vector<double> offs(static_cast<size_t>(q.Q));
  auto offset = [&](const std::vector<float>& p, int i, int c) {
    return double(p[size_t(c) * q.Q + i]) - q.bhat[size_t(c) * q.Q + i];
  };
  for (int i = 0; i < q.Q; ++i)
    offs[i] = std::sqrt(offset(full.points, i, 0) * offset(full.points, i, 0) +
                        offset(full.points, i, 1) * offset(full.points, i, 1) +
                        offset(full.points, i, 2) * offset(full.points, i, 2));
  std::vector<double> sorted = offs;
  std::sort(sorted.begin(), sorted.end());
  // an untrained head's offsets lie close together: one d below all, one above all, one inside them
  int below = 0, between = 0, beyond = 0;
  for (const double dd : {sorted.front() * 0.45, sorted[sorted.size() / 2] * 0.8, sorted.back() * 1.01}) {
    const float d = static_cast<float>(dd);
    ASSERT_GT(d, 0.f);
    const auto faded = cn.canonical_shape(rt, q, cfg.transf_scaling, true, kCoarseNormalNear, d);
    EXPECT_EQ(faded.normals, full.normals);
    for (int i = 0; i < q.Q; ++i) {
      const double o = offs[i];
      const double want = o <= d ? 0.0 : o >= 2 * d ? 1.0 : o / d - 1.0;
      (o <= d ? below : o >= 2 * d ? beyond : between)++;
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(offset(faded.points, i, c), want * offset(full.points, i, c), 1e-6) << i << " d " << d;
    }
  }
  EXPECT_GT(below, 0);
  EXPECT_GT(between, 0);
  EXPECT_GT(beyond, 0);
  const auto body = cn.canonical_shape(rt, q, cfg.transf_scaling, false, 0.f, 1e3f);  // every point the body's
  for (size_t k = 0; k < body.points.size(); ++k) ASSERT_FLOAT_EQ(body.points[k], q.bhat[k]) << k;
  // fine.base_near_torso: only the torso's queries (the dominant joint's region) take the body's points
  const auto torso = cn.canonical_shape(rt, q, cfg.transf_scaling, false, 0.f, 1e3f, true);
  int on_torso = 0;
  ASSERT_EQ(q.region.size(), static_cast<size_t>(q.Q));
  const auto& names = test_body().joint_names;
  for (int i = 0; i < q.Q; ++i) {
    const std::string& joint = names[dominant_joint(&q.w_body[i], subject.joints(), q.Q)];
    const bool is_torso = region_of_joint(joint) == Region::kTorso;
    ASSERT_EQ(q.region[i], static_cast<unsigned char>(region_of_joint(joint))) << i;
    on_torso += is_torso;
    for (int c = 0; c < 3; ++c) {
      const size_t k = size_t(c) * q.Q + i;
      ASSERT_FLOAT_EQ(torso.points[k], is_torso ? q.bhat[k] : full.points[k]) << i << " " << joint;
    }
  }
  EXPECT_GT(on_torso, q.Q / 10);
  EXPECT_LT(on_torso, q.Q / 2);  // the arms, legs and head keep their coarse offsets
  // ... and training stores the faded base (the avatar's coarse points are the fine stage's base)
  ModelConfig near_all = cfg;
  near_all.fine.base_near = 1.f;      // the key's largest: every coarse offset is far below 1 m
  near_all.fine.base_near_torso = 0;  // every query (the default is the torso's only)
  TrainResult rn;
  const Avatar an = train_round_trip(rt, near_all, cap, "base_near", &rn);
  EXPECT_FLOAT_EQ(an.config.fine.base_near, 1.f);
  ASSERT_EQ(rn.avatar.coarse_points.size(), q.bhat.size());
  for (size_t k = 0; k < q.bhat.size(); ++k) ASSERT_FLOAT_EQ(rn.avatar.coarse_points[k], q.bhat[k]) << k;
  EXPECT_FLOAT_EQ(make_config("quick", "skirt", {{"fine", {{"base_near", 0.02}}}}).fine.base_near, 0.02f);
  EXPECT_FLOAT_EQ(make_config("quick").fine.base_near, 0.02f);  // the defaults, both presets
  EXPECT_EQ(make_config("paper").fine.base_near_torso, 1);
  EXPECT_EQ(make_config("quick", "skirt", {{"fine", {{"base_near_torso", 1}}}}).fine.base_near_torso, 1);
}

TEST(AvatarFile, DamagedAndNewerFilesAreRefused) {
  Avatar a;
  a.config = make_config("quick");
  a.body_spec = kSpec;
  a.params = {1, 2, 3};
  a.query_face = {0, 1};
  a.query_bary = {1, 0, 0, 0, 1, 0};
  const std::string dir = test::temp_dir();
  a.save(dir + "/ok.skirt");
  EXPECT_NO_THROW(Avatar::load(dir + "/ok.skirt"));
  std::vector<char> bytes;
  {
    std::ifstream f(dir + "/ok.skirt", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), {});
  }
  auto write = [&](const std::string& name, const std::vector<char>& b) {
    std::ofstream(dir + "/" + name, std::ios::binary).write(b.data(), b.size());
    return dir + "/" + name;
  };
  auto flipped = bytes;
  flipped[flipped.size() - 20] ^= 0x5a;
  try {
    Avatar::load(write("flip.skirt", flipped));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("damaged"), std::string::npos) << e.what();
  }
  auto truncated = bytes;
  truncated.resize(truncated.size() / 2);
  EXPECT_THROW(Avatar::load(write("trunc.skirt", truncated)), Error);
  auto newer = bytes;
  newer[8] = 99;  // the format version field
  try {
    Avatar::load(write("new.skirt", newer));
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kVersion);
    EXPECT_NE(std::string(e.what()).find("newer"), std::string::npos) << e.what();
  }
}

// The bar: the quick config (epochs cut to fit the suite) on a small synthetic short-skirt
// sequence, evaluated on held-out poses. The yardstick is the posed naked body, which misses the skirt.
TEST(ModelTrain, QuickConfigLearnsAShortSkirtOnHeldOutPoses) {
  Runtime& rt = test::runtime();
  std::vector<CaptureFrame> held_out;
  std::vector<std::vector<float>> held_out_body;
  const Capture cap = synth_short_skirt(12, 8000, &held_out, &held_out_body);
  double naked_cd = 0;
  for (size_t i = 0; i < held_out.size(); ++i) {
    std::vector<float> vn;
    body::compute_vertex_normals(held_out_body[i], test_body().faces, vn);
    const auto pb = geometry::PointBatch::upload(rt, {held_out_body[i]});
    const auto sb = geometry::PointBatch::upload(rt, {held_out[i].scan_points});
    naked_cd += geometry::evaluate_metrics(rt, pb, geometry::upload_field(rt, pb, {vn}, 3), sb,
                                           geometry::upload_field(rt, sb, {held_out[i].scan_normals}, 3))
                    .cd /
                held_out.size();
  }
  const char* env = std::getenv("SKIRT_TEST_QUICK_EPOCHS");
  const int epochs = env ? std::atoi(env) : 24;
  const nlohmann::json o = {{"scan_points", 8000},
                            {"coarse", {{"epochs", epochs}}},
                            {"fine", {{"epochs", epochs}}},
                            {"loss", {{"normal_start_epoch", epochs / 2}}}};
  const auto t0 = std::chrono::steady_clock::now();
  const TrainResult r = train(rt, make_config("quick", "skirt", o, "test"), cap, kSpec, {});
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(r.finished);
  Animator an(rt, r.avatar, test_body(), 3);
  const auto ev = an.evaluate(held_out, 8000);
  std::printf(
      "quick SkiRT, %d epochs on %zu frames (%.0f s): held-out CD %.2f x1e-4 m^2 (the naked body %.2f), "
      "NML %.3f x1e-1\n",
      epochs, cap.frames.size(), secs, 1e4 * ev.metrics.cd, 1e4 * naked_cd, 10 * ev.metrics.nml);
  RecordProperty("heldout_cd", std::to_string(ev.metrics.cd));
  RecordProperty("naked_cd", std::to_string(naked_cd));
  // Measured here: 3.4e-4 against the naked body's 8.2e-4 (24 epochs). The bounds leave room for
  // float-atomics noise and other devices, and still fail an avatar that did not learn the skirt.
  EXPECT_LT(ev.metrics.cd, 0.6 * naked_cd);
  EXPECT_LT(ev.metrics.cd, 5e-4);
  EXPECT_LT(ev.metrics.nml, 0.15);
}
