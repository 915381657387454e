// test_synth.cpp: the synthetic captures (lib/synth): motion programs and the train/test split,
// determinism, cloth penetration, the skirt staying one surface between the legs, outward scan normals,
// hidden body parts removed, raw-scan holes, and the dataset format (round trip, malformed folders,
// ReSynth-style frames).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "body/procedural_body.hpp"
#include "io/npy.hpp"
#include "io/ply.hpp"
#include "synth/collider.hpp"
#include "synth/dataset.hpp"
#include "synth/metrics.hpp"
#include "synth/motion.hpp"
#include "synth/scan.hpp"
#include "synth/sequence.hpp"
#include "synth/synthesize.hpp"
#include "test_support.hpp"

namespace skirt::synth {
namespace {

namespace fs = std::filesystem;

const body::BodyModel& model() {
  static const body::BodyModel m = body::make_procedural_body();
  return m;
}

int joint(const char* name) {
  const auto& n = model().joint_names;
  return static_cast<int>(std::find(n.begin(), n.end(), name) - n.begin());
}

// A simulated sequence kept in memory (no scans: tests scan the frames they check).
struct SimRun {
  std::vector<FrameState> frames;
  std::unique_ptr<SequenceSynth> synth;
};

SynthOptions stress_options(OutfitKind outfit) {
  SynthOptions o;
  o.outfit = outfit;
  o.settle_frames = 15;
  o.make_scans = false;
  o.normalize = false;
  // The between-legs stress: a wide stance, then a kick with each leg.
  o.program_train = {{MotionKind::kStepApart, 1.0f, 1.f, 1.f, 1}, {MotionKind::kKick, 1.6f, 1.f, 2.f, 1}};
  return o;
}

const SimRun& run(OutfitKind outfit) {
  static std::map<OutfitKind, SimRun> cache;
  auto it = cache.find(outfit);
  if (it != cache.end()) return it->second;
  SimRun r;
  SynthOptions o = stress_options(outfit);
  if (outfit == OutfitKind::kLongDress || outfit == OutfitKind::kTshirtTrousers ||
      outfit == OutfitKind::kJacketTrousers)
    o.program_train = {{MotionKind::kWalk, 1.0f, 1.f, 1.f, 1}};
  r.synth = std::make_unique<SequenceSynth>(model(), o);
  r.synth->run(Split::kTrain, [&](const FrameState& st) { r.frames.push_back(st); });
  return cache.emplace(outfit, std::move(r)).first->second;
}

std::vector<float> leg_point(const body::JointTransforms& jt, int f, int hip, int knee, int ankle, float y) {
  // The point of the polyline hip -> knee -> ankle at height y (empty if it does not reach y).
  const int J = jt.joints;
  auto P = [&](int j) { return &jt.posed_joints[(static_cast<size_t>(f) * J + j) * 3]; };
  const int chain[3] = {hip, knee, ankle};
  for (int s = 0; s < 2; ++s) {
    const float* a = P(chain[s]);
    const float* b = P(chain[s + 1]);
    if ((a[1] - y) * (b[1] - y) <= 0.f && a[1] != b[1]) {
      const float t = (y - a[1]) / (b[1] - a[1]);
      return {a[0] + t * (b[0] - a[0]), y, a[2] + t * (b[2] - a[2])};
    }
  }
  return {};
}

// ---- motion ----

TEST(SynthMotion, ProgramsAreSmoothAndTestPosesAreNotInTraining) {
  const Motion train = make_motion(model(), Split::kTrain, 120, 30.f, 5, false);
  const Motion test = make_motion(model(), Split::kTest, 120, 30.f, 5, false);
  ASSERT_EQ(train.frames, 120);
  ASSERT_EQ(test.frames, 120);
  std::map<std::string, int> kinds_train, kinds_test;
  for (auto& l : train.label) ++kinds_train[l];
  for (auto& l : test.label) ++kinds_test[l];
  EXPECT_TRUE(kinds_train.count("walk") && kinds_train.count("turn") && kinds_train.count("step_apart"));
  EXPECT_TRUE(kinds_test.count("kick"));
  EXPECT_FALSE(kinds_train.count("kick"));
  const int J = model().num_joints;
  for (const Motion* m : {&train, &test})
    for (int f = 1; f < m->frames; ++f)
      for (int k = 3; k < J * 3; ++k) {
        ASSERT_TRUE(std::isfinite(m->poses[f * J * 3 + k]));
        // No jumps: at most 0.4 rad per frame (12 rad/s, a fast kick's knee) between segments too.
        ASSERT_LT(std::abs(m->poses[f * J * 3 + k] - m->poses[(f - 1) * J * 3 + k]), 0.4f) << "frame " << f;
      }
  // Test poses (body joints, root excluded) are away from the training poses: apart from the near-neutral
  // transitions between segments, and the kicks are far from anything in training.
  int far = 0;
  float farthest = 0.f;
  for (int f = 0; f < test.frames; ++f) {
    float best = 1e30f;
    for (int g = 0; g < train.frames; ++g) {
      float d = 0;
      for (int k = 3; k < J * 3; ++k) d += std::pow(test.poses[f * J * 3 + k] - train.poses[g * J * 3 + k], 2.f);
      best = std::min(best, d);
    }
    far += std::sqrt(best) > 0.05f;
    farthest = std::max(farthest, std::sqrt(best));
  }
  std::printf("[synth] test frames farther than 0.05 rad from every training pose: %d / %d (max %.2f)\n", far,
              test.frames, farthest);
  EXPECT_GE(far, test.frames * 0.7) << "test poses too close to training poses";
  EXPECT_GT(farthest, 0.8f);
}

TEST(SynthMotion, KickRaisesTheThighAndStepApartOpensTheLegs) {
  const Motion kick = procedural_motion(model(), {{MotionKind::kKick, 1.5f, 1.f, 1.f, 1}}, 30.f);
  const Motion step = procedural_motion(model(), {{MotionKind::kStepApart, 2.f, 1.f, 1.f, 1}}, 30.f);
  body::PoseBatch b{kick.frames, kick.poses, kick.trans, {}};
  const auto jt = body::forward_kinematics(model(), b);
  float best_knee = -1e9f;
  const int lk = joint("left_knee"), lh = joint("left_hip");
  for (int f = 0; f < kick.frames; ++f)
    best_knee = std::max(best_knee, jt.posed_joints[(f * 24 + lk) * 3 + 1] - jt.posed_joints[(f * 24 + lh) * 3 + 1]);
  EXPECT_GT(best_knee, -0.2f) << "the kicking knee should rise towards hip height";
  body::PoseBatch s{step.frames, step.poses, step.trans, {}};
  const auto js = body::forward_kinematics(model(), s);
  const int la = joint("left_ankle"), ra = joint("right_ankle");
  const int mid = step.frames / 2;
  const float gap0 = js.posed_joints[la * 3] - js.posed_joints[ra * 3];
  const float gap = js.posed_joints[(mid * 24 + la) * 3] - js.posed_joints[(mid * 24 + ra) * 3];
  EXPECT_GT(gap, gap0 + 0.15f);
}

TEST(SynthMotion, LeadInStartsNeutralAndEndsAtFrameZero) {
  const Motion m = make_motion(model(), Split::kTest, 30, 30.f, 2, false);
  const Motion lead = settle_lead_in(model(), m, 12);
  ASSERT_EQ(lead.frames, 12);
  const int J3 = model().num_joints * 3;
  for (int k = 0; k < J3; ++k) EXPECT_NEAR(lead.poses[11 * J3 + k], m.poses[k], 1e-5f);
  EXPECT_NEAR(lead.trans[11 * 3 + 1], m.trans[1], 1e-6f);
}

TEST(SynthMotion, BvhOrFallback) {
  Motion m;
  const bool have = bvh_motion(model(), Split::kTrain, 20, 30.f, {}, &m);
  if (!fs::exists("/usr/share/assimp/models/BVH/01_01.bvh")) {
    EXPECT_FALSE(have);
    const Motion f = make_motion(model(), Split::kTrain, 20, 30.f, 1, true);
    EXPECT_EQ(f.source, "procedural");
    return;
  }
  ASSERT_TRUE(have);
  EXPECT_EQ(m.frames, 20);
  EXPECT_NEAR(m.fps, 30.f, 0.5f);
  Motion t;
  ASSERT_TRUE(bvh_motion(model(), Split::kTest, 20, 30.f, {}, &t));
  EXPECT_NE(m.source, t.source) << "train and test come from different clips";
  BvhMotionOptions missing;
  missing.train_clip = "/nonexistent/clip.bvh";
  EXPECT_EQ(make_motion(model(), Split::kTrain, 20, 30.f, 1, true, missing).source, "procedural");
}

TEST(SynthMotion, RejectsModelsWithoutSmplJointNames) {
  body::BodyModel m = model();
  m.joint_names[4] = "knee_l";
  EXPECT_THROW(procedural_motion(m, {{MotionKind::kWalk, 1.f, 1.f, 1.f, 1}}, 30.f), Error);
  EXPECT_THROW(procedural_motion(model(), {}, 30.f), Error);
}

// ---- garments ----

TEST(SynthGarment, OutfitsAreSingleSurfacesWithPins) {
  for (OutfitKind k : {OutfitKind::kShortSkirt, OutfitKind::kLongSkirt, OutfitKind::kLongDress,
                       OutfitKind::kTshirtTrousers, OutfitKind::kJacketTrousers}) {
    const Outfit o = make_outfit(model(), k);
    for (const Garment& g : o.garments) {
      SCOPED_TRACE(g.name);
      EXPECT_EQ(count_components(g.num_vertices(), g.faces), 1);
      EXPECT_GT(g.pins.size(), 20u);
      EXPECT_EQ(g.pin_rest.size(), g.pins.size() * 3);
      // Tops: neck, hem, two sleeves (one hem loop: the jacket's hem stays above the crotch's branch point).
      const bool top = g.name == "tshirt" || g.name == "jacket";
      const size_t expected_openings = top ? 4 : g.name == "trousers" ? 3 : 2;
      EXPECT_EQ(g.openings.size(), expected_openings);
    }
  }
  EXPECT_EQ(parse_outfit("long_dress"), OutfitKind::kLongDress);
  EXPECT_EQ(parse_outfit("jacket_trousers"), OutfitKind::kJacketTrousers);
  EXPECT_THROW(parse_outfit("kilt"), Error);
}

// ---- simulation ----

void check_penetration(const SimRun& r, int stride) {
  const Outfit& o = r.synth->outfit();
  for (size_t f = 0; f < r.frames.size(); f += stride)
    for (size_t g = 0; g < o.garments.size(); ++g) {
      const PenetrationStats p = penetration(r.frames[f].body_vertices, model().faces, r.frames[f].garment_vertices[g]);
      EXPECT_GE(p.fraction_ok, 0.995f) << o.garments[g].name << " frame " << f << ": " << p.inside_beyond_tolerance
                                       << " vertices deeper than 5 mm, deepest " << p.min_signed_distance;
    }
}

TEST(SynthCloth, NoGarmentVertexInsideTheBody) {
  check_penetration(run(OutfitKind::kShortSkirt), 5);
  check_penetration(run(OutfitKind::kLongSkirt), 8);
  check_penetration(run(OutfitKind::kLongDress), 10);
  check_penetration(run(OutfitKind::kTshirtTrousers), 10);
  check_penetration(run(OutfitKind::kJacketTrousers), 10);
}

// The jacket is the loose non-skirt case: over the simulated walk its lowest band (the bottom 10 % of
// its vertices by height) stands at least 5 cm off the body on average, 1.25x the T-shirt's (whose hem
// is loose too: about 4.6 cm), and hangs at least 1 cm lower than the T-shirt's hem.
TEST(SynthCloth, JacketHangsLooserAndLowerThanTheTshirt) {
  auto hem_band = [](OutfitKind k, float& mean_dist, float& lowest) {
    const SimRun& r = run(k);
    const size_t top = r.synth->outfit().garments.size() - 1;  // the outer layer
    double sum = 0;
    long n = 0;
    lowest = 1e30f;
    for (size_t f = 0; f < r.frames.size(); f += 10) {
      const auto& bv = r.frames[f].body_vertices;
      const auto& gv = r.frames[f].garment_vertices[top];
      MeshCollider body_near(0.2f);
      body_near.set_frame(bv, bv, model().faces);
      std::vector<float> ys;
      for (size_t i = 1; i < gv.size(); i += 3) ys.push_back(gv[i]);
      std::nth_element(ys.begin(), ys.begin() + ys.size() / 10, ys.end());
      const float cut = ys[ys.size() / 10];
      for (size_t i = 0; i < gv.size(); i += 3) {
        lowest = std::min(lowest, gv[i + 1]);
        if (gv[i + 1] > cut) continue;
        const ColliderHit h = body_near.query(&gv[i], 1.f);
        sum += h.found ? std::abs(h.dist) : 0.2f;
        ++n;
      }
    }
    mean_dist = static_cast<float>(sum / std::max(1L, n));
  };
  float jd, jl, td, tl;
  hem_band(OutfitKind::kJacketTrousers, jd, jl);
  hem_band(OutfitKind::kTshirtTrousers, td, tl);
  RecordProperty("jacket_hem_mm", std::to_string(jd * 1000));
  RecordProperty("tshirt_hem_mm", std::to_string(td * 1000));
  EXPECT_GE(jd, 0.05f) << "T-shirt " << td;
  EXPECT_GE(jd, 1.25f * td) << "T-shirt " << td;
  EXPECT_LT(jl, tl - 0.01f);
}

// The skirt stays one surface between the legs: one connected component, no triangle stretched beyond
// 6x its rest area and 99 % of them below 1.6x (tearing would need far more), and a horizontal slice between the waist
// and the hem is exactly one closed loop that encloses both legs (where they cross that height).
void check_between_legs(OutfitKind outfit) {
  const SimRun& r = run(outfit);
  const Garment& g = r.synth->outfit().garments[0];
  ASSERT_TRUE(g.skirt);
  const Motion& m = r.synth->motion();
  body::PoseBatch b{m.frames, m.poses, m.trans, {}};
  const auto jt = body::forward_kinematics(model(), b);
  float worst_area = 0.f;
  int legs_checked = 0;
  for (size_t f = 0; f < r.frames.size(); f += 3) {
    SCOPED_TRACE("frame " + std::to_string(f) + " (" + r.frames[f].label + ")");
    const auto& v = r.frames[f].garment_vertices[0];
    EXPECT_EQ(count_components(g.num_vertices(), g.faces), 1);
    const StretchStats s = stretch(g, v);
    worst_area = std::max(worst_area, s.max_area_ratio);
    EXPECT_LT(s.max_area_ratio, 6.f);  // a leg pinching one hem triangle reaches ~4x; a tear is unbounded
    EXPECT_LT(s.p99_area_ratio, 1.6f);
    // Halfway between the lowest waist vertex and the highest hem vertex: every column of the skirt
    // crosses this height once, even when a kick lifts the hem in front.
    float waist = 1e9f, hem = -1e9f;
    for (int i : g.openings[0]) waist = std::min(waist, v[i * 3 + 1]);
    for (int i : g.openings[1]) hem = std::max(hem, v[i * 3 + 1]);
    const float y = 0.5f * (waist + hem);
    const SliceResult sl = slice(v, g.faces, y);
    ASSERT_GE(sl.loops.size(), 1u);
    EXPECT_EQ(sl.open_chains, 0);
    // Small extra loops are folds; a split skirt would put each leg in its own loop.
    std::vector<int> owner;
    for (auto [h, k, a] :
         {std::tuple{"left_hip", "left_knee", "left_ankle"}, {"right_hip", "right_knee", "right_ankle"}}) {
      const auto p = leg_point(jt, static_cast<int>(f), joint(h), joint(k), joint(a), y);
      if (p.empty()) continue;
      int in = -1;
      for (size_t l = 0; l < sl.loops.size(); ++l)
        if (loop_contains(sl.loops[l], p[0], p[2])) in = static_cast<int>(l);
      EXPECT_GE(in, 0) << h << " leg outside every skirt loop";
      owner.push_back(in);
      ++legs_checked;
    }
    if (owner.size() == 2) EXPECT_EQ(owner[0], owner[1]) << "the legs are in different loops: the skirt split";
  }
  EXPECT_GT(legs_checked, 10);
  std::printf("[synth] %s: worst triangle area ratio %.2f, frames checked %zu, leg crossings %d\n", g.name.c_str(),
              worst_area, (r.frames.size() + 2) / 3, legs_checked);
}

TEST(SynthCloth, ShortSkirtStaysOneSurfaceBetweenTheLegs) { check_between_legs(OutfitKind::kShortSkirt); }
TEST(SynthCloth, LongSkirtStaysOneSurfaceBetweenTheLegs) { check_between_legs(OutfitKind::kLongSkirt); }

TEST(SynthCloth, SkirtSwingsWithTheMotion) {
  // The hem moves relative to the pelvis during the kick (it does not just follow rigidly).
  const SimRun& r = run(OutfitKind::kLongSkirt);
  const Garment& g = r.synth->outfit().garments[0];
  float lo = 1e9f, hi = -1e9f;
  for (const FrameState& st : r.frames) {
    float z = 0;
    for (int i : g.openings[1]) z += st.garment_vertices[0][i * 3 + 2] / g.openings[1].size();
    z -= st.trans[2];
    lo = std::min(lo, z), hi = std::max(hi, z);
  }
  EXPECT_GT(hi - lo, 0.03f);
}

TEST(SynthCloth, BvhDrivenSkirtStaysOutsideTheBody) {
  if (!fs::exists("/usr/share/assimp/models/BVH/01_01.bvh")) GTEST_SKIP() << "assimp-testmodels not installed";
  SynthOptions o;
  o.use_bvh = true;
  o.frames = 24;
  o.settle_frames = 12;
  o.make_scans = false;
  SequenceSynth s(model(), o);
  int checked = 0;
  s.run(Split::kTrain, [&](const FrameState& st) {
    if (st.index % 6 != 5) return;
    const PenetrationStats p = penetration(st.body_vertices, model().faces, st.garment_vertices[0]);
    EXPECT_GE(p.fraction_ok, 0.995f) << "frame " << st.index;
    ++checked;
  });
  EXPECT_EQ(checked, 4);
  EXPECT_NE(s.motion().source.find("01_01.bvh"), std::string::npos);
}

// ---- scans ----

ScanCloud scan_of(const SimRun& r, size_t f, const ScanOptions& so, uint64_t seed) {
  ScanMesh bm{&r.frames[f].body_vertices, &model().faces};
  return sample_scan(bm, r.synth->outfit().garments, r.frames[f].garment_vertices, so, seed);
}

TEST(SynthScan, NormalsPointOutwardAndHiddenSkinIsRemoved) {
  for (OutfitKind k : {OutfitKind::kShortSkirt, OutfitKind::kTshirtTrousers}) {
    const SimRun& r = run(k);
    const size_t f = r.frames.size() / 2;
    ScanOptions so;
    const ScanCloud c = scan_of(r, f, so, 7);
    ASSERT_EQ(c.points.size(), 40000u * 3);
    ASSERT_EQ(c.normals.size(), c.points.size());
    const auto& bv = r.frames[f].body_vertices;
    // Direction from the body's nearest point; on the skin itself (closer than 3 mm) the body normal.
    MeshCollider body_near(0.05f);
    body_near.set_frame(bv, bv, model().faces);
    int outward = 0, n = 0;
    for (size_t i = 0; i < c.points.size(); i += 3 * 20, ++n) {
      const float* p = &c.points[i];
      const ColliderHit h = body_near.query(p, 1.f);
      float dir[3];
      if (h.found) {
        for (int d = 0; d < 3; ++d) dir[d] = std::abs(h.dist) < 0.003f ? h.normal[d] : p[d] - h.point[d];
      } else {
        float best = 1e30f;
        size_t bi = 0;
        for (size_t v = 0; v < bv.size(); v += 3) {
          const float dd =
              std::pow(p[0] - bv[v], 2.f) + std::pow(p[1] - bv[v + 1], 2.f) + std::pow(p[2] - bv[v + 2], 2.f);
          if (dd < best) best = dd, bi = v;
        }
        for (int d = 0; d < 3; ++d) dir[d] = p[d] - bv[bi + d];
      }
      outward += dir[0] * c.normals[i] + dir[1] * c.normals[i + 1] + dir[2] * c.normals[i + 2] > 0.f;
    }
    EXPECT_GE(outward, 0.99 * n) << outfit_name(k);
    // No scan point lies on the skin inside a garment.
    const Garment& outer = r.synth->outfit().garments.back();
    std::vector<float> pts;
    std::vector<int> tris;
    closed_surface(outer, r.frames[f].garment_vertices.back(), pts, tris);
    VerticalParity inside(pts, tris);
    int hidden_skin = 0;
    MeshCollider skin(0.01f);
    skin.set_frame(bv, bv, model().faces);
    for (size_t i = 0; i < c.points.size(); i += 3) {
      const ColliderHit h = skin.query(&c.points[i], 1.f);
      if (h.found && std::abs(h.dist) < 0.002f && inside.inside(&c.points[i])) ++hidden_skin;
    }
    EXPECT_LT(hidden_skin, 40) << outfit_name(k) << ": skin points under the garment";
  }
}

TEST(SynthScan, RawModeCutsScannerHoles) {
  const SimRun& r = run(OutfitKind::kShortSkirt);
  const size_t f = 0;
  ScanOptions clean;
  clean.points = 20000;
  ScanOptions raw = clean;
  raw.raw = true;
  const ScanCloud a = scan_of(r, f, clean, 3);
  const ScanCloud b = scan_of(r, f, raw, 3);
  EXPECT_EQ(a.points.size(), 20000u * 3);
  EXPECT_LT(b.points.size(), a.points.size());
  EXPECT_GT(b.hidden_unseen, 200);
  EXPECT_GT(b.hidden_patches, 50);
  EXPECT_EQ(static_cast<int>(b.points.size() / 3) + b.hidden_unseen + b.hidden_patches, 20000);
  // The soles (facing down, near the floor) are seen by no camera.
  auto soles = [](const ScanCloud& c) {
    int n = 0;
    for (size_t i = 0; i < c.points.size(); i += 3) n += c.points[i + 1] < 0.1f && c.normals[i + 1] < -0.95f;
    return n;
  };
  EXPECT_GT(soles(a), 50);
  EXPECT_LE(soles(b), soles(a) / 10);
}

TEST(SynthScan, DeterministicFromTheSeed) {
  SynthOptions o;
  o.frames = 4;
  o.settle_frames = 6;
  o.scan.points = 5000;
  o.seed = 11;
  auto collect = [&](const SynthOptions& opt) {
    std::vector<float> all;
    SequenceSynth s(model(), opt);
    s.run(Split::kTest,
          [&](const FrameState& st) { all.insert(all.end(), st.scan.points.begin(), st.scan.points.end()); });
    return all;
  };
  const auto a = collect(o), b = collect(o);
  ASSERT_EQ(a.size(), 4u * 5000 * 3);
  EXPECT_TRUE(a == b) << "same seed, different points";
  o.seed = 12;
  EXPECT_FALSE(collect(o) == a);
}

// ---- dataset ----

CaptureFrame small_frame(int i, int J = 24, int S = 0) {
  CaptureFrame f;
  const auto p = test::random_floats(300 * 3, 100 + i);
  f.points = p;
  for (size_t k = 0; k < p.size(); k += 3) {
    const float l = std::sqrt(p[k] * p[k] + p[k + 1] * p[k + 1] + p[k + 2] * p[k + 2]) + 1e-6f;
    f.normals.insert(f.normals.end(), {p[k] / l, p[k + 1] / l, p[k + 2] / l});
  }
  f.poses = test::random_floats(J * 3, 200 + i, -0.5f, 0.5f);
  f.trans = {0.1f * i, 0.9f, -0.2f};
  f.betas = test::random_floats(S, 300 + i);
  f.body_vertices = test::random_floats(50 * 3, 400 + i);
  return f;
}

SubjectInfo small_info(int S = 0) {
  SubjectInfo info;
  info.subject = "unit";
  info.outfit = "short_skirt";
  info.shape_coefficients = S;
  info.seed = 9;
  return info;
}

std::string write_small(const std::string& dir, int S = 0) {
  DatasetWriter w(dir, small_info(S));
  for (int i = 0; i < 3; ++i) w.add("train", small_frame(i, 24, S));
  for (int i = 0; i < 2; ++i) w.add("test", small_frame(10 + i, 24, S));
  w.set_motion("train", "procedural");
  w.finish();
  return dir;
}

TEST(SynthDataset, RoundTrip) {
  const std::string dir = write_small(test::temp_dir() + "/subject", 10);
  const Dataset d = open_dataset(dir);
  EXPECT_EQ(d.layout, DatasetLayout::kSkirt);
  EXPECT_EQ(d.num_frames("train"), 3);
  EXPECT_EQ(d.num_frames("test"), 2);
  EXPECT_EQ(d.info.shape_coefficients, 10);
  EXPECT_EQ(d.info.seed, 9);
  EXPECT_EQ(d.info.motion.at("train"), "procedural");
  EXPECT_TRUE(fs::exists(dir + "/frames/test/frame_0001.ply"));
  for (int i = 0; i < 2; ++i) {
    const CaptureFrame got = load_frame(d, "test", i), want = small_frame(10 + i, 24, 10);
    EXPECT_EQ(got.name, "frame_000" + std::to_string(i));
    EXPECT_EQ(got.points, want.points);
    EXPECT_EQ(got.normals, want.normals);
    EXPECT_EQ(got.poses, want.poses);
    EXPECT_EQ(got.trans, want.trans);
    EXPECT_EQ(got.betas, want.betas);
    EXPECT_EQ(got.body_vertices, want.body_vertices);
  }
  EXPECT_THROW(load_frame(d, "val", 0), Error);
  EXPECT_THROW(load_frame(d, "test", 2), Error);
}

std::string message_of(const std::string& dir) {
  try {
    open_dataset(dir);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void write_text(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(SynthDataset, RejectsMalformedFolders) {
  const std::string base = test::temp_dir();
  auto fresh = [&](const std::string& name) { return write_small(base + "/" + name); };
  EXPECT_NE(message_of(base + "/nothing").find("not a folder"), std::string::npos);
  fs::create_directories(base + "/empty");
  EXPECT_NE(message_of(base + "/empty").find("not a dataset"), std::string::npos);

  std::string d = fresh("nokey");
  io::write_npz(
      d + "/frames/train/frame_0001.npz",
      {{"trans", io::make_npy(std::vector<float>{0, 0, 0}, {3})}, {"betas", io::make_npy(std::vector<float>{}, {0})}},
      false);
  EXPECT_NE(message_of(d).find("frames/train/frame_0001.npz: missing key 'poses'"), std::string::npos) << message_of(d);

  d = fresh("shape");
  io::write_npz(d + "/frames/test/frame_0000.npz",
                {{"poses", io::make_npy(std::vector<float>(70, 0.f), {70})},
                 {"trans", io::make_npy(std::vector<float>{0, 0, 0}, {3})},
                 {"betas", io::make_npy(std::vector<float>{}, {0})}},
                false);
  EXPECT_NE(message_of(d).find("frame_0000.npz: entry 'poses': shape (70,), expected (72,)"), std::string::npos)
      << message_of(d);

  d = fresh("noply");
  fs::remove(d + "/frames/train/frame_0002.ply");
  EXPECT_NE(message_of(d).find("frames/train/frame_0002.ply: missing"), std::string::npos) << message_of(d);

  d = fresh("nonormals");
  io::PlyData bare;
  bare.positions = {0, 0, 0, 1, 1, 1};
  io::write_ply(d + "/frames/train/frame_0000.ply", bare);
  EXPECT_NE(message_of(d).find("frame_0000.ply: no normals"), std::string::npos) << message_of(d);

  d = fresh("nan");
  CaptureFrame bad = small_frame(0);
  bad.trans[1] = NAN;
  io::write_npz(d + "/frames/train/frame_0000.npz",
                {{"poses", io::make_npy(bad.poses, {72})},
                 {"trans", io::make_npy(bad.trans, {3})},
                 {"betas", io::make_npy(std::vector<float>{}, {0})}},
                false);
  EXPECT_NE(message_of(d).find("entry 'trans': element 1 is NaN/Inf"), std::string::npos) << message_of(d);

  d = fresh("json");
  write_text(d + "/subject.json", R"({"format": "skirt-dataset", "version": 1, "subject": "x", "outfit": "y",
    "body_model": {"name": "procedural", "joints": 24, "shape_coefficients": 0}, "splits": {"train": []}})");
  EXPECT_NE(message_of(d).find("subject.json: missing key 'fps'"), std::string::npos) << message_of(d);
  write_text(d + "/subject.json", R"({"format": "skirt-dataset", "version": 1, "subject": "x", "outfit": "y", "fps": 30,
    "body_model": {"name": "procedural", "joints": 24, "shape_coefficients": 0}, "splits": {"val": ["frame_0000"]}})");
  EXPECT_NE(message_of(d).find("unknown split 'val'"), std::string::npos) << message_of(d);
  write_text(d + "/subject.json", R"({"format": "skirt-dataset", "version": 1, "subject": "x", "outfit": "y", "fps": -1,
    "body_model": {"name": "procedural", "joints": 24, "shape_coefficients": 0}, "splits": {"train": ["frame_0000"]}})");
  EXPECT_NE(message_of(d).find("'fps' must be a positive number"), std::string::npos) << message_of(d);
  write_text(d + "/subject.json", "{\"format\": \"skirt-dataset\", \"version\": ");
  EXPECT_NE(message_of(d).find("subject.json"), std::string::npos) << message_of(d);
  write_text(d + "/subject.json", R"({"format": "skirt-dataset", "version": 7})");
  EXPECT_NE(message_of(d).find("newer than this reader"), std::string::npos) << message_of(d);
}

TEST(SynthDataset, ReadsResynthStyleFrames) {
  const std::string dir = test::temp_dir() + "/resynth_subject";
  for (const char* split : {"train", "test"}) {
    fs::create_directories(dir + "/" + split);
    for (int i = 0; i < 2; ++i) {
      const CaptureFrame f = small_frame(i);
      std::map<std::string, io::NpyArray> a;
      a["scan_pc"] = io::make_npy(f.points, {f.points.size() / 3, 3});
      a["scan_n"] = io::make_npy(f.normals, {f.normals.size() / 3, 3});
      a["body_pose"] = io::make_npy(std::vector<float>(f.poses.begin() + 3, f.poses.end()), {1, 69});
      a["global_orient"] = io::make_npy(std::vector<float>(f.poses.begin(), f.poses.begin() + 3), {3});
      a["transl"] = io::make_npy(f.trans, {1, 3});
      a["betas"] = io::make_npy(std::vector<float>(10, 0.5f), {1, 10});
      a["subj_body_v"] = io::make_npy(f.body_vertices, {f.body_vertices.size() / 3, 3});
      a["posmap256"] = io::make_npy(std::vector<float>(12, 0.f), {2, 2, 3});  // extra keys are ignored
      io::write_npz(dir + "/" + split + "/" + std::string(split) + "_" + std::to_string(i) + ".npz", a, true);
    }
  }
  const Dataset d = open_dataset(dir);
  EXPECT_EQ(d.layout, DatasetLayout::kResynth);
  EXPECT_EQ(d.info.joints, 24);
  EXPECT_EQ(d.info.shape_coefficients, 10);
  EXPECT_EQ(d.num_frames("train"), 2);
  const CaptureFrame f = load_frame(d, "test", 1), want = small_frame(1);
  EXPECT_EQ(f.points, want.points);
  EXPECT_EQ(f.poses, want.poses);
  EXPECT_EQ(f.trans, want.trans);
  EXPECT_EQ(f.body_vertices, want.body_vertices);
  // A CAPE-style 'pose' works too; a frame without any pose is rejected by name.
  std::map<std::string, io::NpyArray> a;
  a["scan_pc"] = io::make_npy(want.points, {want.points.size() / 3, 3});
  a["scan_n"] = io::make_npy(want.normals, {want.normals.size() / 3, 3});
  io::write_npz(dir + "/test/nopose.npz", a, false);
  const std::string msg = message_of(dir);
  EXPECT_NE(msg.find("nopose.npz: missing key 'pose' (or 'body_pose')"), std::string::npos) << msg;
  a["pose"] = io::make_npy(want.poses, {72});
  io::write_npz(dir + "/test/nopose.npz", a, false);
  EXPECT_NE(message_of(dir).find("entry 'betas': 10 coefficients, other frames have 0"), std::string::npos)
      << message_of(dir);
  a["betas"] = io::make_npy(std::vector<float>(10, 0.f), {10});
  io::write_npz(dir + "/test/nopose.npz", a, false);
  EXPECT_EQ(open_dataset(dir).num_frames("test"), 3);
}

TEST(SynthDataset, SynthesizesAValidDataset) {
  const std::string dir = test::temp_dir() + "/procedural_long_dress";
  SynthOptions o;
  o.outfit = OutfitKind::kLongDress;
  o.frames = 3;
  o.settle_frames = 4;
  o.scan.points = 3000;
  body::ProceduralBodyParams bp;
  bp.target_vertices = 3000;
  const SynthesizeReport r = synthesize_dataset(dir, o, bp);
  EXPECT_EQ(r.frames_train, 3);
  EXPECT_EQ(r.frames_test, 3);
  EXPECT_EQ(r.scan_points_min, 3000);
  const Dataset d = open_dataset(dir);
  EXPECT_EQ(d.info.outfit, "long_dress");
  EXPECT_EQ(d.info.body_params.at("target_vertices").get<int>(), 3000);
  EXPECT_EQ(d.info.motion.at("test"), "procedural");
  const CaptureFrame f = load_frame(d, "test", 2);
  EXPECT_EQ(f.points.size(), 3000u * 3);
  EXPECT_EQ(f.poses.size(), 72u);
  EXPECT_EQ(f.poses[0], 0.f);  // normalised: no global orientation
  EXPECT_EQ(f.body_vertices.size() % 3, 0u);
  EXPECT_GT(f.body_vertices.size(), 0u);
}

}  // namespace
}  // namespace skirt::synth
