// avatar.cpp: the avatar file, body specs, and the Animator (inference and evaluation).
#include "model/avatar.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "base/container.hpp"
#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "body/procedural_body.hpp"
#include "body/smpl_loader.hpp"
#include "field/lbs_field.hpp"
#include "geometry/nn_grid.hpp"
#include "geometry/point_batch.hpp"
#include "io/json_config.hpp"
#include "model/compose.hpp"
#include "model/networks.hpp"
#include "model/outfit_file.hpp"
#include "model/stage.hpp"
#include "model/subject.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

namespace {
constexpr char kAvatarMagic[8] = {'S', 'K', 'I', 'R', 'T', 'A', 'V', 'T'};

// Refuses a float section holding NaN/Inf: it would reach the kernels as NaN predictions.
void check_finite(const std::vector<float>& v, const std::string& path, const char* section) {
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(ErrorCode::kFormat,
           path + ": section '" + section + "' element " + std::to_string(i) + " is NaN/Inf: the file is damaged");
}

// The value at `key` of an object, or nullptr.
const nlohmann::json* field(const nlohmann::json& o, const char* key) {
  const auto it = o.find(key);
  return it == o.end() ? nullptr : &*it;
}

// The fine network for inference: an Animator never trains.
class InferenceNetwork final : public FineStageNetwork {
 public:
  using FineStageNetwork::FineStageNetwork;
  void backward(const nn::PointView&, const nn::PointView&, const nn::PointView*) override {
    fail(ErrorCode::kInternal, "Animator has no backward pass");
  }
};
}  // namespace

void check_body_spec(const nlohmann::json& spec, const std::string& where) {
  if (!spec.is_object()) fail(ErrorCode::kFormat, where + ": the body spec must be an object, got " + spec.dump());
  const nlohmann::json* kind = field(spec, "kind");
  const std::string k = kind ? io::json_string(*kind, where + ": kind") : "";
  if (k == "procedural") {
    for (const char* key : {"height", "girth", "hips"})
      if (const auto* v = field(spec, key)) io::json_number(*v, -1e6, 1e6, where + ": " + key);
    if (const auto* v = field(spec, "target_vertices")) io::json_int(*v, 0, 10000000, where + ": target_vertices");
  } else if (k == "npz") {
    const nlohmann::json* path = field(spec, "path");
    if (!path || io::json_string(*path, where + ": path").empty())
      fail(ErrorCode::kFormat, where + ": an npz body spec needs a non-empty 'path'");
    if (const auto* v = field(spec, "sha256")) io::json_string(*v, where + ": sha256");
  } else {
    fail(ErrorCode::kFormat, where + ": unknown body spec kind '" + k + "' (valid: procedural, npz)");
  }
  if (const auto* b = field(spec, "betas")) {
    if (!b->is_array() || b->size() > 1000)
      fail(ErrorCode::kFormat, where + ": betas must be a list of at most 1000 numbers");
    for (const auto& x : *b) io::json_number(x, -1e6, 1e6, where + ": betas entry");
  }
}

void Avatar::save(const std::string& path) const {
  BinWriter w;
  w.add("config", to_json(config).dump());
  w.add("body", body_spec.dump());
  w.add("params", params);
  w.add("state", state);
  w.add("coarse_points", coarse_points);
  w.add("w_field", w_field);
  w.add("coarse_params", coarse_params);
  w.add("coarse_state", coarse_state);
  w.add("query_face", query_face);
  w.add("query_bary", query_bary);
  w.add("meta", meta.dump());
  if (!outfits.empty()) save_outfits(w, *this);
  {  // temp files of this path left by a writer killed mid-write
    const std::filesystem::path p(path);
    remove_stale_temp_files(p.has_parent_path() ? p.parent_path().string() : ".", p.filename().string());
  }
  w.save(path, kAvatarMagic, kAvatarVersion);
}

Avatar Avatar::load(const std::string& path) { return parse(read_file(path), path); }

Avatar Avatar::parse(std::vector<unsigned char> bytes, const std::string& path) {
  BinReader r(std::move(bytes), path, kAvatarMagic, kAvatarVersion, "avatar");
  Avatar a;
  try {
    // Stored sections are checked like user input: types, ranges and sizes before anything is built.
    a.config =
        config_from_json(io::parse_json(r.text("config"), path + ": config"), path + ": config", ErrorCode::kFormat);
    a.body_spec = io::parse_json(r.text("body"), path + ": body");
    check_body_spec(a.body_spec, path + ": body");
    a.meta = io::parse_json(r.text("meta"), path + ": meta");
  } catch (const nlohmann::json::exception& e) {
    fail(ErrorCode::kFormat, path + ": damaged JSON section: " + e.what());
  }
  a.params = r.floats("params");
  a.state = r.floats("state");
  a.coarse_points = r.floats("coarse_points");
  a.w_field = r.floats("w_field");
  if (r.has("coarse_params")) {  // optional: files written before adaptive upsampling lack it
    a.coarse_params = r.floats("coarse_params");
    a.coarse_state = r.floats("coarse_state");
  }
  a.query_face = r.ints("query_face");
  a.query_bary = r.floats("query_bary");
  const std::pair<const char*, const std::vector<float>*> float_sections[] = {{"params", &a.params},
                                                                              {"state", &a.state},
                                                                              {"coarse_points", &a.coarse_points},
                                                                              {"w_field", &a.w_field},
                                                                              {"coarse_params", &a.coarse_params},
                                                                              {"coarse_state", &a.coarse_state},
                                                                              {"query_bary", &a.query_bary}};
  for (const auto& [section, v] : float_sections) check_finite(*v, path, section);
  const size_t Q = a.query_face.size();
  if (Q == 0 || a.query_bary.size() != 3 * Q || (!a.coarse_points.empty() && a.coarse_points.size() != 3 * Q))
    fail(ErrorCode::kFormat, path + ": inconsistent section sizes: the file is damaged");
  if (r.has("outfits")) load_outfits(r, path, a);  // optional: files from before multi-outfit training lack it
  return a;
}

body::BodyModel body_from_spec(const nlohmann::json& spec) {
  check_body_spec(spec, "body spec");
  const std::string kind = spec.value("kind", "");
  if (kind == "procedural") {
    body::ProceduralBodyParams p;
    p.height = spec.value("height", p.height);
    p.girth = spec.value("girth", p.girth);
    p.hips = spec.value("hips", p.hips);
    p.target_vertices = spec.value("target_vertices", p.target_vertices);
    return body::make_procedural_body(p);
  }
  if (kind == "npz") {
    const std::string path = spec.value("path", "");
    // read_file takes regular files of bounded size only: a stored path may name anything.
    const auto bytes = read_file(path);
    Sha256 h;
    h.update(bytes.data(), bytes.size());
    if (spec.contains("sha256") && h.hex() != spec.at("sha256").get<std::string>())
      fail(ErrorCode::kInvalidArgument,
           path + ": this body model file differs from the one the avatar was trained with (SHA-256 mismatch)");
    return body::load_smpl_npz(path);
  }
  fail(ErrorCode::kInvalidArgument, "unknown body spec kind '" + kind + "' (valid: procedural, npz)");
}

struct AnimatorBuffers {
  Buffer base, w_field, normals;
};

struct AnimatorField {
  field::LbsField field;
};

Animator::Animator(Runtime& rt, const Avatar& av, const body::BodyModel& body, int batch, const body::QuerySet* queries)
    : rt_(rt), avatar_(av), batch_(batch), bufs_(std::make_unique<AnimatorBuffers>()) {
  require(batch >= 1 && batch <= 64, ErrorCode::kInvalidArgument, "Animator: batch must be in [1, 64]");
  const ModelConfig& cfg = av.config;
  std::vector<float> betas;
  if (av.body_spec.contains("betas")) betas = av.body_spec.at("betas").get<std::vector<float>>();
  subject_ = std::make_unique<Subject>(rt, body, betas, cfg);
  require(subject_->fine().set.face == av.query_face, ErrorCode::kInvalidArgument,
          "the body model does not match the avatar (its UV query set differs): pass the body it was trained on");
  net_ = std::make_unique<FineNet>(cfg, body.num_joints);
  net_->allocate(rt);
  require(av.params.size() == net_->store().n_params() && av.state.size() == net_->store().n_state(),
          ErrorCode::kFormat, "the avatar's network sizes do not match its config: the file is damaged");
  net_->store().set(rt, av.params);
  net_->store().set_state(rt, av.state);
  if (queries) subject_->set_fine_queries(rt, *queries);
  bind_queries(queries == nullptr);
}

void Animator::set_queries(const body::QuerySet& queries) {
  stage_.reset();  // it refers to the query data and buffers replaced below
  subject_->set_fine_queries(rt_, queries);
  bind_queries(false);
}

void Animator::bind_queries(bool own) {
  const ModelConfig& cfg = avatar_.config;
  const Avatar& av = avatar_;
  const QueryData& q = subject_->fine();
  // The avatar's coarse network (its selected outfit's code), bound to the queries.
  auto coarse_net = [&]() -> CoarseNet& {
    require(!av.coarse_params.empty(), ErrorCode::kUnsupported,
            "this avatar file predates the stored coarse network: re-train it to animate other surface points");
    if (!coarse_) {
      coarse_ = std::make_unique<CoarseNet>(cfg);
      coarse_->allocate(rt_);
      require(av.coarse_params.size() == coarse_->store().n_params() &&
                  av.coarse_state.size() == coarse_->store().n_state(),
              ErrorCode::kFormat, "the avatar's coarse network does not match its config: the file is damaged");
      coarse_->store().set(rt_, av.coarse_params);
      coarse_->store().set_state(rt_, av.coarse_state);
    }
    coarse_->bind(rt_, q, 1);
    return *coarse_;
  };
  // fine.coarse_normal: the decoder's normal input is the coarse shape's normal, from the same network
  // and the same forward pass as the base points at other queries.
  const bool normals = cfg.coarse_normal_input();
  CoarseNet::CanonicalShape shape;
  if (normals || (!own && !av.coarse_points.empty()))
    shape = coarse_net().canonical_shape(rt_, q, cfg.transf_scaling, normals, cfg.coarse_normal_near(),
                                         cfg.fine.base_near, cfg.fine.base_near_torso != 0);
  if (av.coarse_points.empty()) {
    bufs_->base = Buffer::from(rt_, q.bhat);
  } else if (own) {
    bufs_->base = Buffer::from(rt_, av.coarse_points);
  } else {  // the coarse shape at other points: the avatar's coarse network run there, as the trainer's
    bufs_->base = Buffer::from(rt_, shape.points);
  }
  bufs_->normals = normals ? Buffer::from(rt_, shape.normals) : Buffer();
  // The field at the base points, where the weights are the field's or the LBS network's prior.
  const bool need_field = cfg.animation_needs_field(), pin = net_->needs_lbs_freedom();
  bufs_->w_field = Buffer();
  Buffer freedom;  // fine.lbs_pin's: a function of the base points, the body and the config
  if (need_field && own) {
    require(!av.w_field.empty(), ErrorCode::kFormat, "the avatar lacks its field weights: the file is damaged");
    bufs_->w_field = Buffer::from(rt_, av.w_field);
    if (pin) lbs_freedom(rt_, cfg, q, bufs_->base, freedom);
  } else if (need_field) {  // the field is a function of the body and config: rebuilt once, queried here
    if (!field_) field_ = std::make_unique<AnimatorField>(AnimatorField{build_field(rt_, subject_->body(), cfg)});
    query_field(rt_, field_->field, cfg, q, bufs_->base, bufs_->w_field, pin ? &freedom : nullptr);
  }
  const Buffer* w_field = need_field ? &bufs_->w_field : nullptr;
  net_->bind(rt_, q, batch_, /*cache_geometry=*/true, w_field,  // z_fine features and LBS weights, once
             freedom ? &freedom : nullptr);
  if (bufs_->normals) net_->set_query_normals(rt_, bufs_->normals);
  StageInputs in = fine_stage_inputs(cfg, q, batch_, bufs_->base, w_field);
  in.w_target = nullptr;  // no L_LBS: an Animator never trains
  stage_ = std::make_unique<Stage>(rt_, cfg, *subject_, std::make_unique<InferenceNetwork>(rt_, *net_), in);
}

Animator::~Animator() = default;

int Animator::num_points() const { return subject_->fine().Q; }

std::vector<float> Animator::skinning_weights() {
  const int Q = num_points(), J = subject_->joints();
  if (!net_->has_lbs())
    return avatar_.config.lbs_weights == LbsWeights::kField ? avatar_.w_field : subject_->fine().w_body;
  const auto w = nn::download(rt_, net_->weights());  // [J][batch*Q], frame 0 first
  std::vector<float> out(static_cast<size_t>(J) * Q);
  for (int k = 0; k < J; ++k)
    std::copy_n(w.begin() + static_cast<size_t>(k) * Q * batch_, Q, out.begin() + static_cast<size_t>(k) * Q);
  return out;
}

std::vector<float> Animator::base_points() const {
  return avatar_.coarse_points.empty() ? subject_->fine().bhat : avatar_.coarse_points;
}

void Animator::run_batch(const PosedFrames& posed, int first, int count) {
  stage_->load_poses(rt_, posed, first, count);
  stage_->forward(rt_, false);
}

namespace {
// Geometry layout [f][3][gpad] -> per-frame interleaved [Q][3].
void unpack(const std::vector<float>& g, int f, int Q, int gpad, float* out) {
  for (int i = 0; i < Q; ++i)
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(i) * 3 + c] = g[(static_cast<size_t>(f) * 3 + c) * gpad + i];
}
}  // namespace

void Animator::animate(const std::vector<float>& poses, const std::vector<float>& trans, int frames,
                       std::vector<float>& points, std::vector<float>& normals) {
  require(frames >= 1, ErrorCode::kInvalidSize, "animate: no frames");
  const PosedFrames posed = pose_frames(rt_, *subject_, poses, trans, frames, false, false);  // validates NaN/sizes
  const int Q = num_points(), gpad = stage_->pred().pad;
  points.assign(static_cast<size_t>(frames) * Q * 3, 0.f);
  normals.assign(points.size(), 0.f);
  for (int first = 0; first < frames; first += batch_) {
    const int count = std::min(batch_, frames - first);
    run_batch(posed, first, count);
    const auto x = stage_->pred().xyz.to_vector(rt_), n = stage_->pred_normals().to_vector(rt_);
    for (int f = 0; f < count; ++f) {
      unpack(x, f, Q, gpad, points.data() + static_cast<size_t>(first + f) * Q * 3);
      unpack(n, f, Q, gpad, normals.data() + static_cast<size_t>(first + f) * Q * 3);
    }
  }
}

namespace {
// kNN radii (mean distance to the k-1 nearest others) of one interleaved [n][3] cloud.
std::vector<float> knn_radii(Runtime& rt, const std::vector<float>& xyz, int k) {
  const geometry::PointBatch pb = geometry::PointBatch::upload(rt, {xyz});
  geometry::PointGrid grid;
  grid.build(rt, pb);
  Buffer radius;
  grid.knn_radius_self(rt, radius, k);
  auto r = radius.to_vector(rt);
  r.resize(xyz.size() / 3);
  return r;
}

// A deterministic per-(seed, frame, loop) sampling seed.
uint32_t mix_seed(uint32_t seed, uint32_t frame, uint32_t loop) {
  uint32_t h = seed * 0x9E3779B1u ^ (frame + 0x7F4A7C15u) * 0x85EBCA77u ^ (loop + 1u) * 0xC2B2AE3Du;
  h ^= h >> 16;
  return h * 0x27D4EB2Fu;
}
}  // namespace

void Animator::upsample_frame(const float* pose, const float* trans, const UpsampleOptions& o, uint32_t seed,
                              std::vector<float>& P, std::vector<float>& N) {
  const int J = subject_->joints();
  const std::vector<float> p(pose, pose + 3 * J);
  const std::vector<float> t = trans ? std::vector<float>(trans, trans + 3) : std::vector<float>{};
  std::vector<int> faces = avatar_.query_face;
  const int first = first_loop_samples(static_cast<int>(faces.size()), o);
  for (int l = 0; l < o.loops; ++l) {
    const auto w = upsample_point_weights(knn_radii(rt_, P, geometry::PointGrid::kRadiusK), o);
    const SurfaceSamples s = sample_weighted_faces(subject_->body(), faces, w, first / (l + 1),
                                                   mix_seed(o.seed, seed, static_cast<uint32_t>(l)));
    if (s.face.empty()) break;  // a perfectly even cloud: nothing to add
    const body::QuerySet qs = body::make_query_set_at(subject_->body(), s.face, s.bary);
    if (extra_)
      extra_->set_queries(qs);
    else
      extra_ = std::make_unique<Animator>(rt_, avatar_, subject_->body(), 1, &qs);
    std::vector<float> p2, n2;
    extra_->animate(p, t, 1, p2, n2);
    P.insert(P.end(), p2.begin(), p2.end());
    N.insert(N.end(), n2.begin(), n2.end());
    faces.insert(faces.end(), s.face.begin(), s.face.end());
  }
}

void Animator::animate_device(const std::vector<float>& poses, const std::vector<float>& trans, int frames,
                              cl_mem points, cl_mem normals) {
  require(frames >= 1, ErrorCode::kInvalidSize, "animate: no frames");
  const PosedFrames posed = pose_frames(rt_, *subject_, poses, trans, frames, false, false);  // validates NaN/sizes
  const unsigned Q = static_cast<unsigned>(num_points()), gpad = static_cast<unsigned>(stage_->pred().pad);
  require(static_cast<size_t>(frames) * Q * 3 <= 0xFFFFFFFFu, ErrorCode::kInvalidSize,
          "animate: more than 2^32 output floats in one call");
  for (int first = 0; first < frames; first += batch_) {
    const int count = std::min(batch_, frames - first);
    run_batch(posed, first, count);
    const unsigned off = static_cast<unsigned>(first) * Q * 3;
    to_interleaved(rt_, Q, static_cast<unsigned>(count), 3, {stage_->pred().xyz.mem(), 3 * gpad, gpad}, off, points);
    to_interleaved(rt_, Q, static_cast<unsigned>(count), 3, {stage_->pred_normals().mem(), 3 * gpad, gpad}, off,
                   normals);
  }
  rt_.finish();
}

void Animator::animate_upsampled(const std::vector<float>& poses, const std::vector<float>& trans, int frames,
                                 const UpsampleOptions& o, std::vector<std::vector<float>>& points,
                                 std::vector<std::vector<float>>& normals) {
  validate(o);
  require(subject_->fine().set.face == avatar_.query_face, ErrorCode::kInvalidArgument,
          "animate_upsampled: this animator is bound to other points than the avatar's queries");
  std::vector<float> all_p, all_n;
  animate(poses, trans, frames, all_p, all_n);  // validates poses and sizes
  const size_t per = static_cast<size_t>(num_points()) * 3;
  const int J = subject_->joints();
  points.assign(frames, {});
  normals.assign(frames, {});
  for (int f = 0; f < frames; ++f) {
    points[f].assign(all_p.begin() + f * per, all_p.begin() + (f + 1) * per);
    normals[f].assign(all_n.begin() + f * per, all_n.begin() + (f + 1) * per);
    upsample_frame(poses.data() + static_cast<size_t>(f) * J * 3, trans.empty() ? nullptr : trans.data() + 3 * f, o,
                   static_cast<uint32_t>(f), points[f], normals[f]);
  }
}

EvalResult Animator::evaluate(const std::vector<CaptureFrame>& frames, int scan_points,
                              std::vector<std::vector<float>>* points, std::vector<std::vector<float>>* normals,
                              const UpsampleOptions* upsample,
                              const std::function<bool(int done, int total)>& progress) {
  const bool up = upsample && upsample->loops > 0;
  if (up) {
    validate(*upsample);
    require(subject_->fine().set.face == avatar_.query_face, ErrorCode::kInvalidArgument,
            "evaluate: this animator is bound to other points than the avatar's queries");
  }
  require(!frames.empty(), ErrorCode::kInvalidSize, "evaluate: no frames");
  const FrameStore st = make_frame_store(rt_, *subject_, frames, scan_points, 0, false, false);
  const int F = st.frames(), Q = num_points(), gpad = stage_->pred().pad;
  auto report = [&](int done) {
    if (progress && !progress(done, F))
      fail(ErrorCode::kCancelled,
           "evaluation cancelled after " + std::to_string(done) + " of " + std::to_string(F) + " frames");
  };
  report(0);
  geometry::Metrics total;
  geometry::PointGrid grid;
  Buffer radius;
  geometry::RadiusStats radii;
  if (points) points->assign(F, {});
  if (normals) normals->assign(F, {});
  for (int first = 0; first < F; first += batch_) {
    const int count = std::min(batch_, F - first);
    std::vector<int> idx(batch_);
    for (int f = 0; f < batch_; ++f) idx[f] = first + std::min(f, count - 1);  // pad with the last frame
    stage_->load(rt_, st, idx);
    stage_->forward(rt_, false);
    // With upsampling, the batch's clouds are grown on the host and evaluated from there.
    std::vector<std::vector<float>> up_p, up_n;
    geometry::PointBatch up_batch;
    Buffer up_normals;
    if (up) {
      const auto x = stage_->pred().xyz.to_vector(rt_), n = stage_->pred_normals().to_vector(rt_);
      up_p.assign(batch_, {}), up_n.assign(batch_, {});
      for (int f = 0; f < count; ++f) {
        up_p[f].resize(static_cast<size_t>(Q) * 3), up_n[f].resize(static_cast<size_t>(Q) * 3);
        unpack(x, f, Q, gpad, up_p[f].data());
        unpack(n, f, Q, gpad, up_n[f].data());
        const CaptureFrame& cf = frames[first + f];
        require(cf.pose.size() == static_cast<size_t>(subject_->joints()) * 3, ErrorCode::kInvalidSize,
                "evaluate: a frame's pose has the wrong size");
        upsample_frame(cf.pose.data(), cf.trans.empty() ? nullptr : cf.trans.data(), *upsample,
                       static_cast<uint32_t>(first + f), up_p[f], up_n[f]);
      }
      for (int f = count; f < batch_; ++f) up_p[f] = up_p[count - 1], up_n[f] = up_n[count - 1];
      up_batch = geometry::PointBatch::upload(rt_, up_p);
      up_normals = geometry::upload_field(rt_, up_batch, up_n, 3);
    }
    const geometry::PointBatch& pred = up ? up_batch : stage_->pred();
    const Buffer& pred_n = up ? up_normals : stage_->pred_normals();
    const auto m = geometry::evaluate_metrics(rt_, pred, pred_n, stage_->scan(), stage_->scan_normals());
    grid.build(rt_, pred);
    grid.add_radius_stats(rt_, pred, count, radius, radii);
    for (int f = 0; f < count; ++f) {
      total.cd_frames.push_back(m.cd_frames[f]);
      total.s2m_frames.push_back(m.s2m_frames[f]);
      total.m2s_frames.push_back(m.m2s_frames[f]);
      total.nml_frames.push_back(m.nml_frames[f]);
    }
    if (up) {
      for (int f = 0; f < count; ++f) {
        if (points) (*points)[first + f] = std::move(up_p[f]);
        if (normals) (*normals)[first + f] = std::move(up_n[f]);
      }
    } else if (points || normals) {
      const auto x = stage_->pred().xyz.to_vector(rt_), n = stage_->pred_normals().to_vector(rt_);
      for (int f = 0; f < count; ++f) {
        if (points) {
          (*points)[first + f].resize(static_cast<size_t>(Q) * 3);
          unpack(x, f, Q, gpad, (*points)[first + f].data());
        }
        if (normals) {
          (*normals)[first + f].resize(static_cast<size_t>(Q) * 3);
          unpack(n, f, Q, gpad, (*normals)[first + f].data());
        }
      }
    }
    report(first + count);
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  total.cd = mean(total.cd_frames), total.s2m = mean(total.s2m_frames);
  total.m2s = mean(total.m2s_frames), total.nml = mean(total.nml_frames);
  EvalResult out;
  out.metrics = total;
  out.radius_mean = radii.mean();
  out.radius_std = radii.std();
  return out;
}

}  // namespace skirt::model
