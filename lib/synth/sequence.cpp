// sequence.cpp: SequenceSynth: motion -> posed bodies -> cloth simulation (garment layers in order,
// each colliding with the body and the layers inside it) -> per-frame scans and body parameters.
#include "synth/sequence.hpp"

#include <cmath>
#include <memory>

#include "base/clock.hpp"
#include "base/error.hpp"
#include "body/posing.hpp"

namespace skirt::synth {

namespace {

// Skinned pin positions of garment g at frame f: Σ_j w_j A_j [x; 1].
void pin_positions(const Garment& g, const body::JointTransforms& jt, int f, const float* offset,
                   std::vector<float>& out) {
  const int J = jt.joints;
  out.resize(g.pins.size() * 3);
  const float* A = &jt.A[static_cast<size_t>(f) * J * 16];
  for (size_t i = 0; i < g.pins.size(); ++i) {
    const float* x = &g.pin_rest[i * 3];
    const float* w = &g.pin_weights[i * J];
    double p[3] = {0, 0, 0};
    for (int j = 0; j < J; ++j) {
      if (w[j] == 0.f) continue;
      const float* a = A + j * 16;
      for (int r = 0; r < 3; ++r)
        p[r] += w[j] * (a[r * 4] * x[0] + a[r * 4 + 1] * x[1] + a[r * 4 + 2] * x[2] + a[r * 4 + 3]);
    }
    for (int r = 0; r < 3; ++r) out[i * 3 + r] = static_cast<float>(p[r]) + (offset ? offset[r] : 0.f);
  }
}

// p' = R^T (p - c) + J0 for points (c = t + J0), n' = R^T n for normals.
void unroot(std::vector<float>& v, const std::array<float, 9>& R, const float* c, const float* j0, bool is_normal) {
  for (size_t i = 0; i + 2 < v.size(); i += 3) {
    float d[3];
    for (int k = 0; k < 3; ++k) d[k] = is_normal ? v[i + k] : v[i + k] - c[k];
    for (int k = 0; k < 3; ++k)
      v[i + k] = R[0 * 3 + k] * d[0] + R[1 * 3 + k] * d[1] + R[2 * 3 + k] * d[2] + (is_normal ? 0.f : j0[k]);
  }
}

}  // namespace

void validate_synth_options(const SynthOptions& o) {
  auto in = [](long long v, long long lo, long long hi, const char* what) {
    require(v >= lo && v <= hi, ErrorCode::kInvalidArgument,
            std::string("SynthOptions: ") + what + " = " + std::to_string(v) + " is outside [" + std::to_string(lo) +
                ", " + std::to_string(hi) + "]");
  };
  in(o.frames, 1, kMaxSynthFrames, "frames");
  in(o.settle_frames, 1, kMaxSynthFrames, "settle_frames");
  in(o.scan.points, 1, kMaxSynthScanPoints, "scan.points");
  in(o.scan.views, 1, 1024, "scan.views");
  in(o.scan.resolution, 16, 8192, "scan.resolution");
  in(o.scan.patches, 0, 10000, "scan.patches");
  require(std::isfinite(o.fps) && o.fps > 0.f && o.fps <= 10000.f, ErrorCode::kInvalidArgument,
          "SynthOptions: fps must be in (0, 10000]");
  require(std::isfinite(o.garment_resolution) && o.garment_resolution > 0.f && o.garment_resolution <= 16.f,
          ErrorCode::kInvalidArgument, "SynthOptions: garment_resolution must be in (0, 16]");
}

SequenceSynth::SequenceSynth(const body::BodyModel& model, const SynthOptions& options)
    : model_(model), options_(options) {
  validate_synth_options(options);
  outfit_ = make_outfit(model, options.outfit, options.garment_resolution);
}

void SequenceSynth::run(Split split, const std::function<void(const FrameState&)>& on_frame) {
  const SynthOptions& o = options_;
  const std::vector<MotionSegment>& program = split == Split::kTrain ? o.program_train : o.program_test;
  motion_ = program.empty() ? make_motion(model_, split, o.frames, o.fps, o.seed, o.use_bvh, o.bvh)
                            : procedural_motion(model_, program, o.fps);
  const Motion lead = settle_lead_in(model_, motion_, o.settle_frames);
  const int F = lead.frames + motion_.frames, J = model_.num_joints;
  body::PoseBatch batch;
  batch.frames = F;
  batch.poses = lead.poses;
  batch.poses.insert(batch.poses.end(), motion_.poses.begin(), motion_.poses.end());
  batch.trans = lead.trans;
  batch.trans.insert(batch.trans.end(), motion_.trans.begin(), motion_.trans.end());
  const body::JointTransforms jt = body::forward_kinematics(model_, batch);
  const body::PosedMeshes posed = body::pose_cpu(model_, batch);
  const size_t V3 = static_cast<size_t>(model_.num_vertices) * 3;
  const float dt = 1.f / motion_.fps;

  // Start: the body in the neutral stance (the garments' build pose) and the garments, moved to the
  // lead-in's first translation.
  const float* t0 = &batch.trans[0];
  body::PoseBatch start;
  start.frames = 1;
  start.poses = neutral_pose(model_);
  std::vector<float> body_prev = body::pose_cpu(model_, start).vertices;
  for (size_t i = 0; i < V3; ++i) body_prev[i] += t0[i % 3];
  const int G = static_cast<int>(outfit_.garments.size());
  std::vector<std::unique_ptr<ClothSolver>> solvers;
  std::vector<std::vector<float>> pins_prev(G), pins_cur(G), garment_prev(G);
  std::vector<MeshCollider> layer(G, MeshCollider(0.02f));
  for (int g = 0; g < G; ++g) {
    const Garment& gm = outfit_.garments[g];
    solvers.push_back(std::make_unique<ClothSolver>(gm, o.cloth));
    solvers[g]->translate(t0);
    garment_prev[g] = solvers[g]->positions();
    pins_prev[g].resize(gm.pins.size() * 3);
    for (size_t i = 0; i < gm.pins.size(); ++i)
      for (int k = 0; k < 3; ++k) pins_prev[g][i * 3 + k] = gm.rest[gm.pins[i] * 3 + k] + t0[k];
  }
  MeshCollider body_col(0.02f);
  for (int f = 0; f < F; ++f) {
    const double t_start = now_seconds();
    std::vector<float> body_cur(posed.vertices.begin() + f * V3, posed.vertices.begin() + (f + 1) * V3);
    // Only body faces near some garment enter the contact grid.
    float roi[6] = {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
    for (auto& sv : solvers) {
      float lo[3], hi[3];
      sv->bounds(lo, hi);
      for (int k = 0; k < 3; ++k)
        roi[k] = std::min(roi[k], lo[k] - 0.15f), roi[3 + k] = std::max(roi[3 + k], hi[k] + 0.15f);
    }
    body_col.set_frame(body_prev, body_cur, model_.faces, roi);
    for (int g = 0; g < G; ++g) {
      const Garment& gm = outfit_.garments[g];
      pin_positions(gm, jt, f, nullptr, pins_cur[g]);
      std::vector<Collision> cols{{&body_col, gm.thickness}};
      for (int h = 0; h < g; ++h) cols.push_back({&layer[h], 0.005f});
      solvers[g]->step_frame(dt, pins_prev[g], pins_cur[g], cols);
      if (g + 1 < G) layer[g].set_frame(garment_prev[g], solvers[g]->positions(), gm.faces);
      garment_prev[g] = solvers[g]->positions();
      pins_prev[g] = pins_cur[g];
    }
    body_prev = body_cur;
    if (f < lead.frames) continue;
    const int m = f - lead.frames;
    FrameState st;
    st.index = m;
    st.split = split;
    st.label = motion_.label[m];
    st.pose.assign(motion_.poses.begin() + m * J * 3, motion_.poses.begin() + (m + 1) * J * 3);
    st.trans.assign(motion_.trans.begin() + m * 3, motion_.trans.begin() + m * 3 + 3);
    st.body_vertices = std::move(body_cur);
    st.garment_vertices = garment_prev;
    st.seconds_sim = now_seconds() - t_start;
    const double t_scan = now_seconds();
    if (o.make_scans) {
      ScanMesh bm{&st.body_vertices, &model_.faces};
      st.scan = sample_scan(bm, outfit_.garments, st.garment_vertices, o.scan,
                            (static_cast<uint64_t>(o.seed) << 32) ^ (static_cast<uint64_t>(split) << 20) ^ m);
    }
    if (o.normalize) {
      const std::array<float, 9> R = body::rodrigues(&st.pose[0]);
      const float* j0 = &model_.rest_joints[0];
      const float c[3] = {st.trans[0] + j0[0], st.trans[1] + j0[1], st.trans[2] + j0[2]};
      unroot(st.body_vertices, R, c, j0, false);
      for (auto& gv : st.garment_vertices) unroot(gv, R, c, j0, false);
      unroot(st.scan.points, R, c, j0, false);
      unroot(st.scan.normals, R, c, j0, true);
      st.pose[0] = st.pose[1] = st.pose[2] = 0.f;
      st.trans = {0.f, 0.f, 0.f};
    }
    st.seconds_scan = now_seconds() - t_scan;
    on_frame(st);
  }
}

}  // namespace skirt::synth
