// test_model_outfits.cpp: several outfits in one avatar (shared networks, one code per outfit) and a
// new outfit fitted to a single scan with the networks frozen. On tiny synthetic outfits of the
// procedural body: a two-outfit run animates each outfit by name (each closer to its own scans than
// the other outfit is), the outfit list survives the file and old single-outfit files still load; a
// held-out outfit fitted from one frame beats the naked body on that outfit's held-out poses and
// comes within a stated factor of the outfit trained on its whole sequence; malformed fits are refused.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "body/mesh_normals.hpp"
#include "body/procedural_body.hpp"
#include "geometry/metrics.hpp"
#include "geometry/point_batch.hpp"
#include "model/avatar.hpp"
#include "model/fit.hpp"
#include "model/naked.hpp"
#include "model/outfits.hpp"
#include "model/trainer.hpp"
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

const nlohmann::json kSpec = {{"kind", "procedural"}};

using OutfitData = test::SynthCapture;

const OutfitData& outfit(synth::OutfitKind kind) {
  static std::map<synth::OutfitKind, OutfitData> cache;
  auto it = cache.find(kind);
  if (it == cache.end()) it = cache.emplace(kind, test::synth_capture(test_body(), kind, 8, 3000, true)).first;
  return it->second;
}

int test_epochs() {
  const char* e = std::getenv("SKIRT_TEST_OUTFIT_EPOCHS");
  return e ? std::atoi(e) : 12;
}

ModelConfig tiny_config(int epochs) {
  const nlohmann::json o = {{"batch", 2},
                            {"scan_points", 2000},
                            {"coarse", {{"query_res", 32}, {"epochs", epochs}, {"code_dim", 16}, {"width", 48}}},
                            {"fine",
                             {{"query_res", 48},
                              {"epochs", epochs},
                              {"width", 48},
                              {"unet_nf", 4},
                              {"pose_feat", 8},
                              {"geom_feat", 8},
                              {"geom_map_res", 16},
                              {"lbs_width", 32},
                              {"lbs_warmup_steps", 300}}},
                            {"loss", {{"normal_start_epoch", epochs / 2}, {"adaptive_start_epoch", 2}}},
                            {"field", {{"res_xy", 32}, {"res_z", 13}}}};
  return make_config("quick", "skirt", o, "test");
}

// Mean CD of the posed naked body against the held-out scans.
// The naked body's held-out CD, from the library (model::evaluate_naked_body, what `skirt eval --naked`
// reports); checked against the same metric of the synthesiser's own posed bodies (an independent
// posing of the same body: forward kinematics in the simulator, vertex normals from the mesh).
double naked_cd(Runtime& rt, const OutfitData& d) {
  const double lib = evaluate_naked_body(rt, test_body(), d.test, {}).metrics.cd;
  double ref = 0;
  for (size_t i = 0; i < d.test.size(); ++i) {
    std::vector<float> vn;
    body::compute_vertex_normals(d.test_bodies[i], test_body().faces, vn);
    const auto pb = geometry::PointBatch::upload(rt, {d.test_bodies[i]});
    const auto sb = geometry::PointBatch::upload(rt, {d.test[i].scan_points});
    ref += geometry::evaluate_metrics(rt, pb, geometry::upload_field(rt, pb, {vn}, 3), sb,
                                      geometry::upload_field(rt, sb, {d.test[i].scan_normals}, 3))
               .cd /
           d.test.size();
  }
  EXPECT_NEAR(lib, ref, 0.02 * ref) << "the library's naked-body CD against the synthesiser's posed bodies";
  return lib;
}

// Held-out CD of one outfit of an avatar.
double outfit_cd(Runtime& rt, Avatar av, const std::string& name, const OutfitData& d) {
  select_outfit(av, name);
  Animator an(rt, av, test_body(), 2);
  return an.evaluate(d.test, 3000).metrics.cd;
}

const TrainResult& two_outfits() {
  static const TrainResult r =
      train_outfits(test::runtime(), tiny_config(test_epochs()),
                    {outfit(synth::OutfitKind::kTshirtTrousers).train, outfit(synth::OutfitKind::kLongDress).train},
                    {"tshirt", "long_dress"}, kSpec, {});
  return r;
}

}  // namespace

TEST(Outfits, TwoOutfitsTrainAndAnimateEachByName) {
  Runtime& rt = test::runtime();
  const TrainResult& r = two_outfits();
  ASSERT_TRUE(r.finished);
  const Avatar& av = r.avatar;
  for (const char* st : {"coarse", "fine"})
    std::printf("%s: first %s\nlast %s\n", st, r.history[st].front().dump().c_str(),
                r.history[st].back().dump().c_str());
  ASSERT_EQ(outfit_names(av), (std::vector<std::string>{"tshirt", "long_dress"}));
  EXPECT_NE(av.outfits[0].z_fine, av.outfits[1].z_fine);
  EXPECT_NE(av.outfits[0].z_coarse, av.outfits[1].z_coarse);
  EXPECT_NE(av.outfits[0].coarse_points, av.outfits[1].coarse_points);
  const auto& shirt = outfit(synth::OutfitKind::kTshirtTrousers);
  const auto& skirt = outfit(synth::OutfitKind::kLongDress);
  const double ss = outfit_cd(rt, av, "tshirt", shirt), sk = outfit_cd(rt, av, "long_dress", skirt);
  const double cross_ss = outfit_cd(rt, av, "long_dress", shirt), cross_sk = outfit_cd(rt, av, "tshirt", skirt);
  std::printf(
      "held-out CD x1e-4: tshirt %.2f (as long_dress %.2f, naked %.2f), long_dress %.2f (as tshirt %.2f, "
      "naked %.2f)\n",
      1e4 * ss, 1e4 * cross_ss, 1e4 * naked_cd(rt, shirt), 1e4 * sk, 1e4 * cross_sk, 1e4 * naked_cd(rt, skirt));
  // Each outfit's code animates its own garment: closer to its own scans than the other outfit's code.
  EXPECT_LT(ss, cross_ss);
  EXPECT_LT(sk, cross_sk);
  EXPECT_THROW(
      {
        Avatar a = av;
        select_outfit(a, "jacket");
      },
      Error);

  // The file keeps every outfit and the selection; animating a selected outfit after loading is the same.
  const std::string path = test::temp_dir() + "/outfits.avatar";
  Avatar sel = av;
  select_outfit(sel, "long_dress");
  sel.save(path);
  const Avatar back = Avatar::load(path);
  EXPECT_EQ(outfit_names(back), outfit_names(av));
  EXPECT_EQ(back.outfit, 1);
  EXPECT_EQ(back.params, sel.params);
  EXPECT_EQ(back.coarse_points, sel.coarse_points);
}

TEST(Outfits, OldSingleOutfitFilesLoadAsOneOutfit) {
  Runtime& rt = test::runtime();
  const TrainResult& r = two_outfits();
  Avatar old = r.avatar;  // what a file from before multi-outfit training holds: no outfit list
  old.outfits.clear();
  old.outfit = 0;
  const std::string path = test::temp_dir() + "/old.avatar";
  old.save(path);
  Avatar back = Avatar::load(path);
  EXPECT_TRUE(back.outfits.empty());
  EXPECT_EQ(outfit_names(back), std::vector<std::string>{"default"});
  select_outfit(back, "default");
  EXPECT_EQ(back.params, r.avatar.params);
  Animator an(rt, back, test_body(), 1);
  std::vector<float> p, n;
  an.animate(outfit(synth::OutfitKind::kTshirtTrousers).test[0].pose, {}, 1, p, n);
  EXPECT_EQ(p.size(), size_t(back.num_points()) * 3);
  // Fitting onto it gives it an outfit list: its own outfit first, then the new one.
  FitOptions fo;
  fo.name = "refit";
  fo.coarse_steps = 2, fo.fine_steps = 2;
  fit_outfit(rt, back, test_body(), outfit(synth::OutfitKind::kLongDress).train.frames[0], fo);
  EXPECT_EQ(outfit_names(back), (std::vector<std::string>{"default", "refit"}));
  EXPECT_EQ(back.outfits[0].z_fine, r.avatar.outfits[0].z_fine);
}

TEST(Outfits, HeldOutOutfitFittedFromOneScan) {
  Runtime& rt = test::runtime();
  const auto& held = outfit(synth::OutfitKind::kLongSkirt);
  Avatar av = two_outfits().avatar;
  FitOptions fo;
  fo.name = "long_skirt";
  fo.coarse_steps = 100, fo.fine_steps = 150;
  const FitResult fr = fit_outfit(rt, av, test_body(), held.train.frames[0], fo);
  EXPECT_LT(fr.fine_last, fr.fine_first);
  ASSERT_EQ(outfit_names(av).back(), "long_skirt");
  const double fitted = outfit_cd(rt, av, "long_skirt", held);
  // The yardsticks: the naked body, and the outfit trained on its whole sequence with the same config.
  const TrainResult full = train(rt, tiny_config(test_epochs()), held.train, kSpec, {}, "long_skirt");
  const double trained = outfit_cd(rt, full.avatar, "long_skirt", held);
  const double naked = naked_cd(rt, held);
  std::printf(
      "long skirt held-out CD x1e-4: fitted from 1 scan %.2f, trained on %zu frames %.2f, naked %.2f "
      "(fit loss %.4g -> %.4g)\n",
      1e4 * fitted, held.train.frames.size(), 1e4 * trained, 1e4 * naked, fr.fine_first, fr.fine_last);
  // Measured here (12 epochs): fitted 41.7, trained 52.2, naked 106.8 (x1e-4 m^2). One scan shows the
  // outfit in one pose only, so a fitted code may fall short of one trained on the whole sequence; the
  // shared networks carry the pose dependence. Bounds: clearly below the naked body (which misses the
  // skirt), and within 2x of the trained outfit (float-atomics noise, other devices).
  EXPECT_LT(fitted, 0.6 * naked);
  EXPECT_LT(fitted, 2.0 * trained);
}

TEST(Outfits, MalformedFitsAreRefused) {
  Runtime& rt = test::runtime();
  Avatar av = two_outfits().avatar;
  const Avatar before = av;
  CaptureFrame f = outfit(synth::OutfitKind::kLongSkirt).train.frames[0];
  FitOptions fo;
  fo.name = "tshirt";  // taken
  auto code_of = [&](const CaptureFrame& fr, const FitOptions& o) {
    try {
      fit_outfit(rt, av, test_body(), fr, o);
    } catch (const Error& e) {
      return std::make_pair(e.code(), std::string(e.what()));
    }
    return std::make_pair(ErrorCode::kOk, std::string());
  };
  auto e = code_of(f, fo);
  EXPECT_EQ(e.first, ErrorCode::kInvalidArgument);
  EXPECT_NE(e.second.find("already has an outfit named 'tshirt'"), std::string::npos) << e.second;
  fo.name = "bad name!";
  EXPECT_EQ(code_of(f, fo).first, ErrorCode::kInvalidArgument);
  fo.name = "new";
  fo.fine_steps = -1;
  EXPECT_EQ(code_of(f, fo).first, ErrorCode::kInvalidArgument);
  fo.fine_steps = 1;
  CaptureFrame nan_pose = f;
  nan_pose.pose[5] = std::nanf("");
  e = code_of(nan_pose, fo);
  EXPECT_EQ(e.first, ErrorCode::kInvalidValue) << e.second;
  CaptureFrame short_pose = f;
  short_pose.pose.resize(6);
  EXPECT_EQ(code_of(short_pose, fo).first, ErrorCode::kInvalidSize);
  CaptureFrame odd = f;
  odd.scan_normals.resize(odd.scan_normals.size() - 3);  // one normal fewer than points
  EXPECT_EQ(code_of(odd, fo).first, ErrorCode::kInvalidSize);
  CaptureFrame empty = f;
  empty.scan_points.clear(), empty.scan_normals.clear();
  EXPECT_NE(code_of(empty, fo).first, ErrorCode::kOk);
  // Nothing was added by the refused calls.
  EXPECT_EQ(outfit_names(av), outfit_names(before));
  EXPECT_EQ(av.params, before.params);
}

// A multi-outfit run interrupted in the fine stage resumes with every outfit's code and Adam moments
// (the checkpoint's outfit bank) and ends where an uninterrupted run does: bit for bit on a deterministic
// runtime (ctest's test_model_outfits_exact), up to float-atomics noise elsewhere.
TEST(Outfits, ResumedMultiOutfitRunEqualsUninterrupted) {
  Runtime& rt = test::runtime();
  std::vector<Capture> caps;
  for (const auto k : {synth::OutfitKind::kTshirtTrousers, synth::OutfitKind::kLongDress}) {
    Capture c = outfit(k).train;
    c.frames.resize(2);
    caps.push_back(c);
  }
  const nlohmann::json o = {{"batch", 2},
                            {"scan_points", 1000},
                            {"checkpoint_every", 1},
                            {"coarse", {{"query_res", 32}, {"epochs", 2}, {"code_dim", 8}, {"width", 32}}},
                            {"fine",
                             {{"query_res", 32},
                              {"epochs", 3},
                              {"width", 32},
                              {"unet_nf", 4},
                              {"pose_feat", 8},
                              {"geom_feat", 8},
                              {"geom_map_res", 16},
                              {"lbs_width", 32},
                              {"lbs_warmup_steps", 5}}},
                            {"field", {{"res_xy", 16}, {"res_z", 8}}}};
  const ModelConfig cfg = make_config("quick", "skirt", o, "test");
  const std::vector<std::string> names = {"a", "b"};
  const TrainResult u = train_outfits(rt, cfg, caps, names, kSpec, {});
  const TrainResult u2 = train_outfits(rt, cfg, caps, names, kSpec, {});
  TrainOptions part;
  part.checkpoint_dir = test::temp_dir() + "/multi_ckpt";
  part.stop_after_epochs = 3;  // 2 coarse epochs + 1 fine epoch, then "interrupted"
  EXPECT_FALSE(train_outfits(rt, cfg, caps, names, kSpec, part).finished);
  part.stop_after_epochs = -1;
  const TrainResult r = train_outfits(rt, cfg, caps, names, kSpec, part);
  ASSERT_TRUE(r.finished);
  ASSERT_EQ(r.history["resumed"].size(), 1u);
  auto max_diff = [](const std::vector<float>& a, const std::vector<float>& b) {
    double w = 0;
    for (size_t i = 0; i < a.size(); ++i) w = std::max(w, double(std::abs(a[i] - b[i])));
    return w;
  };
  for (int k = 0; k < 2; ++k) {
    const double noise = max_diff(u.avatar.outfits[k].z_fine, u2.avatar.outfits[k].z_fine);
    const double resumed = max_diff(u.avatar.outfits[k].z_fine, r.avatar.outfits[k].z_fine);
    // Codes that restarted from their initial values or lost their moments differ by far more.
    test::expect_resume_matches(resumed, noise, 5e-4, "outfit " + std::to_string(k) + " z_fine");
    std::printf("outfit %d: z_fine resumed vs uninterrupted %.3g (two uninterrupted runs %.3g)\n", k, resumed, noise);
    test::expect_resume_matches(max_diff(u.avatar.outfits[k].z_coarse, r.avatar.outfits[k].z_coarse),
                                max_diff(u.avatar.outfits[k].z_coarse, u2.avatar.outfits[k].z_coarse), 5e-4,
                                "outfit " + std::to_string(k) + " z_coarse");
  }
  test::expect_resume_matches(max_diff(u.avatar.params, r.avatar.params), max_diff(u.avatar.params, u2.avatar.params),
                              2e-2, "parameters");
}
