// trainer.cpp: the two-stage training loop with checkpoints, resumption and progress.
#include "model/trainer.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>

#include "base/clock.hpp"
#include "base/container.hpp"
#include "base/fsutil.hpp"
#include "base/rng.hpp"
#include "base/sha256.hpp"
#include "field/lbs_field.hpp"
#include "io/json_config.hpp"
#include "model/job_estimate.hpp"
#include "model/networks.hpp"
#include "model/outfits.hpp"
#include "model/stage.hpp"
#include "model/subject.hpp"
#include "model/train_cost.hpp"
#include "nn/adam.hpp"
#include "runtime/runtime.hpp"

namespace skirt::model {

namespace {

// The LBS warm-up's Adam learning rate. Not a config key: a new key would change every stored
// config's JSON (and so the checkpoint hash of runs in progress).
constexpr float kLbsWarmupLr = 1e-3f;

constexpr char kCkptMagic[8] = {'S', 'K', 'I', 'R', 'T', 'C', 'K', 'P'};
constexpr uint32_t kCkptVersion = 1;

// The frame order of an epoch: a pure function of (seed, stage, epoch, salt), so resumed runs see the
// same (salt: the outfit; 0 gives the single-outfit order of earlier versions).
std::vector<int> epoch_order(int frames, int seed, const std::string& stage, int epoch, int salt = 0) {
  std::vector<int> o(frames);
  std::iota(o.begin(), o.end(), 0);
  // The portable RNG (std::shuffle's sequence differs between standard libraries), seeded from the key.
  uint64_t h = 1469598103934665603ULL;
  for (int v : {seed, epoch, static_cast<int>(stage.size()), static_cast<int>(stage[0]), salt})
    h = (h ^ static_cast<uint32_t>(v)) * 1099511628211ULL;
  Rng(h).shuffle(o);
  return o;
}

struct Checkpoint {
  int epochs_done = 0;
  std::vector<float> params, state, adam;
  long adam_steps = 0;
  nlohmann::json history;
  std::vector<float> bank;  // multi-outfit runs: every outfit's code and moments (CodeBank::pack)
  int bank_active = 0;
};

std::string ckpt_path(const TrainOptions& o, const std::string& stage) {
  return o.checkpoint_dir.empty() ? "" : o.checkpoint_dir + "/" + stage + ".ckpt";
}

void save_ckpt(const std::string& path, const std::string& config_hash, const Checkpoint& c) {
  BinWriter w;
  w.add("config_hash", config_hash);
  const std::vector<int> meta = {c.epochs_done, static_cast<int>(c.adam_steps)};
  w.add("meta", meta);
  w.add("params", c.params);
  w.add("state", c.state);
  w.add("adam", c.adam);
  w.add("history", c.history.dump());
  if (!c.bank.empty()) {
    w.add("outfit_bank", c.bank);
    w.add("outfit_active", std::vector<int>{c.bank_active});
  }
  w.save(path, kCkptMagic, kCkptVersion);
}

// Reads and checks a checkpoint file; with a config_hash, it must belong to that config. Every defect
// is an Error naming the file (never a crash), so a damaged or foreign file is refused cleanly.
Checkpoint read_ckpt(const std::string& path, const std::string& config_hash) {
  const std::string fix = ": remove it, or train with --fresh / resume = 0";
  BinReader r(path, kCkptMagic, kCkptVersion, "checkpoint");
  if (!config_hash.empty() && r.text("config_hash") != config_hash)
    fail(ErrorCode::kInvalidArgument, path +
                                          ": this checkpoint belongs to another config or dataset; "
                                          "remove it or pick another checkpoint folder");
  Checkpoint c;
  const auto meta = r.ints("meta");
  if (meta.size() != 2 || meta[0] < 0 || meta[0] > 1000000 || meta[1] < 0)
    fail(ErrorCode::kFormat, path + ": damaged meta section" + fix);
  c.epochs_done = meta[0];
  c.adam_steps = meta[1];
  c.params = r.floats("params");
  c.state = r.floats("state");
  c.adam = r.floats("adam");
  for (const auto* v : {&c.params, &c.state, &c.adam})
    for (float x : *v)
      if (!std::isfinite(x)) fail(ErrorCode::kFormat, path + ": holds NaN/Inf values" + fix);
  try {  // parse_json bounds the nesting (the history is dumped again on the next save)
    c.history = io::parse_json(r.text("history"), path + ": history");
  } catch (const Error&) {
    c.history = nlohmann::json();
  }
  if (!c.history.is_object()) fail(ErrorCode::kFormat, path + ": damaged history section" + fix);
  if (r.has("outfit_bank")) {
    c.bank = r.floats("outfit_bank");
    const auto act = r.ints("outfit_active");
    if (act.size() != 1 || act[0] < 0) fail(ErrorCode::kFormat, path + ": damaged outfit section" + fix);
    c.bank_active = act[0];
    for (float x : c.bank)
      if (!std::isfinite(x)) fail(ErrorCode::kFormat, path + ": holds NaN/Inf values" + fix);
  }
  return c;
}

// Loads a checkpoint written for the same config; returns false when absent.
bool load_ckpt(const std::string& path, const std::string& config_hash, Checkpoint& c) {
  if (path.empty()) return false;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return false;  // a stat: never blocks (BinReader refuses non-files)
  c = read_ckpt(path, config_hash);
  return true;
}

// Everything a stage's epochs need.
struct StageRun {
  std::string name;
  int epochs = 0;
  Stage* stage = nullptr;
  nn::ParameterStore* store = nullptr;
  size_t code_off = 0, code_n = 0;
  int phase = 0;                         // its index in the JobEstimate
  CodeBank* bank = nullptr;              // one code per outfit (null: one outfit)
  std::function<void(int)> outfit_data;  // puts outfit k's per-outfit stage inputs in place (or empty)
};

class Loop {
 public:
  Loop(Runtime& rt, const ModelConfig& cfg, const std::vector<FrameStore>& st, const TrainOptions& opt,
       std::string hash, JobEstimate& estimate)
      : rt_(rt), cfg_(cfg), st_(st), opt_(opt), hash_(std::move(hash)), est_(estimate) {}

  // Reports a one-unit phase between the stages (the field): done = 0 at its start, 1 at its end.
  void report_phase(const std::string& name, int phase, int done) {
    if (done == 0)
      est_.begin(phase, now_seconds());
    else
      est_.update(done, now_seconds());
    if (!opt_.progress) return;
    TrainProgress p;
    p.stage = name, p.epochs = 1, p.step = done, p.steps = 1;
    fill_times(p);
    if (!opt_.progress(p)) fail(ErrorCode::kCancelled, "training cancelled before the fine stage (" + name + ")");
  }

  // Runs (or resumes) a stage; returns false when stopped by stop_after_epochs.
  bool run(const StageRun& s, nlohmann::json& history) {
    nn::Adam adam(rt_, *s.store, adam_options(cfg_));
    const std::string path = ckpt_path(opt_, s.name);
    Checkpoint ck;
    int start = 0;
    if (opt_.resume && load_ckpt(path, hash_, ck)) {
      const std::string fix = ": remove it, or train with --fresh / resume = 0";
      if (ck.epochs_done > s.epochs)
        fail(ErrorCode::kFormat, path + ": records more epochs than this config's " + std::to_string(s.epochs) + fix);
      try {
        s.store->set(rt_, ck.params);
        s.store->set_state(rt_, ck.state);
        adam.set_state(rt_, ck.adam, ck.adam_steps);
        if (s.bank) {
          if (ck.bank.empty()) fail(ErrorCode::kInvalidSize, "the checkpoint holds no outfit codes");
          s.bank->unpack(rt_, ck.bank, ck.bank_active);
        }
      } catch (const Error& e) {
        if (e.code() != ErrorCode::kInvalidSize) throw;
        fail(ErrorCode::kFormat, path + ": its sizes do not fit this config (" + e.what() + ")" + fix);
      }
      start = ck.epochs_done;
      history = ck.history;
      // Where each resumed run started, carried by later checkpoints and the avatar (a completed
      // coarse stage followed by a fine checkpoint is recorded by the fine stage alone).
      if (start < s.epochs || s.name == "fine") history["resumed"].push_back({{"stage", s.name}, {"epoch", start}});
      last_saved_ = {s.name, start};
    }
    const int B = s.stage->frames(), outfits = static_cast<int>(st_.size());
    int nb = 0;
    for (const auto& st : st_) nb += (st.frames() + B - 1) / B;
    int current = s.bank ? s.bank->active() : 0;
    if (s.outfit_data) s.outfit_data(current);
    est_.begin(s.phase, now_seconds(), double(start) * nb);
    for (int epoch = start; epoch < s.epochs; ++epoch) {
      if (opt_.stop_after_epochs >= 0 && epochs_run_ >= opt_.stop_after_epochs) return false;
      const float lr_scale = cfg_.lr_scale(epoch, s.epochs);  // of the epoch alone: a resume sees the same
      adam.set_lr_scale(lr_scale);
      // Batches hold frames of one outfit (its code in the store); the outfits' batches are shuffled together.
      std::vector<std::vector<int>> order(outfits);
      std::vector<std::pair<int, int>> batches;  // (outfit, batch)
      for (int o = 0; o < outfits; ++o) {
        order[o] = epoch_order(st_[o].frames(), cfg_.seed, s.name, epoch, o);
        for (int b = 0; b < (st_[o].frames() + B - 1) / B; ++b) batches.push_back({o, b});
      }
      if (outfits > 1) {  // the portable RNG: the same interleaving with every standard library
        Rng g((static_cast<uint64_t>(cfg_.seed) << 32) ^ (static_cast<uint64_t>(epoch) << 8) ^
              static_cast<uint64_t>(s.name[0]));
        g.shuffle(batches);
      }
      std::map<std::string, double> sums;
      double total = 0;
      for (int b = 0; b < nb; ++b) {
        const auto [o, ob] = batches[b];
        if (o != current) {
          if (s.bank) s.bank->activate(rt_, adam, o);
          if (s.outfit_data) s.outfit_data(o);
          current = o;
        }
        const int F = st_[o].frames();
        std::vector<int> idx(B);
        for (int k = 0; k < B; ++k) idx[k] = order[o][(ob * B + k) % F];  // the last batch wraps around
        const StepLosses l =
            train_step(rt_, *s.stage, st_[o], idx, epoch, adam, *s.store, s.code_off, s.code_n, cfg_.loss.latent);
        if (!std::isfinite(l.total))
          fail(ErrorCode::kInvalidValue, s.name + " stage, epoch " + std::to_string(epoch) +
                                             ": the loss became NaN/Inf (learning rate too high for this data?)");
        total += l.total;
        for (const auto& [k, v] : l.terms) sums[k] += v;
        est_.update(double(epoch) * nb + b + 1, now_seconds());
        if (opt_.progress) {
          TrainProgress p;
          p.stage = s.name, p.epoch = epoch, p.epochs = s.epochs, p.step = b, p.steps = nb;
          p.loss = l.total, p.terms = l.terms;
          fill_times(p);
          if (!opt_.progress(p)) {
            if (!path.empty() && epoch > start) save(path, s, adam, epoch, history);
            fail(ErrorCode::kCancelled,
                 "training cancelled in the " + s.name + " stage, epoch " + std::to_string(epoch));
          }
        }
      }
      nlohmann::json e = {{"epoch", epoch}, {"loss", total / nb}};
      if (lr_scale != 1.f) e["lr_scale"] = lr_scale;
      for (const auto& [k, v] : sums) e[k] = v / nb;
      history[s.name].push_back(e);
      ++epochs_run_;
      const bool last = epoch + 1 == s.epochs;
      if (!path.empty() && (last || (epoch + 1) % cfg_.checkpoint_every == 0)) save(path, s, adam, epoch + 1, history);
    }
    if (s.bank) s.bank->sync(rt_, adam);  // the bank holds every outfit's final code
    return true;
  }

 private:
  void fill_times(TrainProgress& p) const {
    p.elapsed_seconds = est_.elapsed();
    p.eta_seconds = est_.remaining();
    p.fraction = est_.fraction();
  }
  void save(const std::string& path, const StageRun& s, nn::Adam& adam, int epochs_done,
            const nlohmann::json& history) {
    Checkpoint c;
    c.epochs_done = epochs_done;
    c.params = s.store->get(rt_);
    c.state = s.store->get_state(rt_);
    c.adam = adam.get_state(rt_);
    c.adam_steps = adam.steps();
    c.history = history;
    if (s.bank) {
      s.bank->sync(rt_, adam);
      c.bank = s.bank->pack(rt_);
      c.bank_active = s.bank->active();
    }
    try {
      save_ckpt(path, hash_, c);
    } catch (const Error& e) {
      if (e.code() != ErrorCode::kIo) throw;
      // The folder was deleted, replaced or made unwritable mid-run: the atomic write left the last
      // good checkpoint as it was (if the folder still holds it).
      const std::string kept = last_saved_.first.empty()
                                   ? "no checkpoint had been written yet"
                                   : "the last good checkpoint (" + last_saved_.first + " stage, " +
                                         std::to_string(last_saved_.second) + " epochs) was not touched";
      fail(ErrorCode::kIo, "cannot write a checkpoint of the " + s.name + " stage after epoch " +
                               std::to_string(epochs_done) + " to the checkpoint folder " + opt_.checkpoint_dir +
                               " (deleted, replaced or no longer writable?): " + e.what() + "; training stopped, " +
                               kept);
    }
    last_saved_ = {s.name, epochs_done};
  }
  Runtime& rt_;
  const ModelConfig& cfg_;
  const std::vector<FrameStore>& st_;
  const TrainOptions& opt_;
  std::string hash_;
  JobEstimate& est_;
  int epochs_run_ = 0;
  std::pair<std::string, int> last_saved_;  // stage and epochs of the newest checkpoint on disk
};

// A hash of everything training depends on: the config, the body and the frames (and, with several
// outfits, their names and frames; one outfit hashes as before multi-outfit training).
std::string training_hash(const ModelConfig& cfg, const std::vector<Capture>& caps,
                          const std::vector<std::string>& names) {
  Sha256 h;
  h.update(to_json(cfg).dump());
  h.update(caps[0].body.vertices.data(), caps[0].body.vertices.size() * sizeof(float));
  h.update(caps[0].body.weights.data(), caps[0].body.weights.size() * sizeof(float));
  for (size_t k = 0; k < caps.size(); ++k) {
    if (caps.size() > 1) h.update(names[k]);
    for (const auto& f : caps[k].frames) {
      h.update(f.pose.data(), f.pose.size() * sizeof(float));
      h.update(f.scan_points.data(), f.scan_points.size() * sizeof(float));
    }
  }
  return h.hex();
}

// Initial codes of outfits 1..n-1 drawn as the first's (N(0, 0.01), the reference's init of z_fine
// and z_coarse), each from its own seed; outfit 0 keeps the store's initial code.
std::vector<std::vector<float>> initial_codes(Runtime& rt, const nn::ParameterStore& store, size_t off, size_t n,
                                              int outfits, int seed) {
  const auto p = store.get(rt);
  std::vector<std::vector<float>> c(outfits);
  c[0].assign(p.begin() + off, p.begin() + off + n);
  for (int k = 1; k < outfits; ++k) c[k] = random_code(n, static_cast<uint32_t>(seed) * 7919u + k);
  return c;
}

}  // namespace

CheckpointInfo inspect_checkpoint(const std::string& path) {
  const Checkpoint c = read_ckpt(path, "");
  CheckpointInfo i;
  i.epochs_done = c.epochs_done;
  i.history = c.history;
  return i;
}

TrainResult train(Runtime& rt, const ModelConfig& cfg, const Capture& cap, const nlohmann::json& body_spec,
                  const TrainOptions& opt, const std::string& outfit) {
  return train_outfits(rt, cfg, {cap}, {outfit}, body_spec, opt);
}

TrainResult train_outfits(Runtime& rt, const ModelConfig& cfg, const std::vector<Capture>& caps,
                          const std::vector<std::string>& names, const nlohmann::json& body_spec,
                          const TrainOptions& opt) {
  const double start_time = now_seconds();  // the estimate's elapsed time includes the setup below
  require(!caps.empty() && caps.size() == names.size(), ErrorCode::kInvalidArgument,
          "training needs at least one dataset and one outfit name per dataset");
  require(caps.size() <= 1000, ErrorCode::kInvalidArgument, "at most 1000 outfits");
  const int n_out = static_cast<int>(caps.size());
  for (int k = 0; k < n_out; ++k) {
    validate_capture(caps[k], "training data");
    check_outfit_name(names[k], "outfit");
    for (int i = 0; i < k; ++i)
      require(names[i] != names[k], ErrorCode::kInvalidArgument,
              "two datasets have the outfit name '" + names[k] + "': outfit names must differ");
    require(caps[k].body.vertices == caps[0].body.vertices && caps[k].body.weights == caps[0].body.weights &&
                caps[k].betas == caps[0].betas,
            ErrorCode::kInvalidArgument,
            "outfit '" + names[k] + "' is of another body or shape than outfit '" + names[0] +
                "': the outfits of one avatar share one body");
  }
  const Capture& cap = caps[0];
  if (!opt.checkpoint_dir.empty() && !make_dirs(opt.checkpoint_dir))
    fail(ErrorCode::kIo, "cannot create the checkpoint folder " + opt.checkpoint_dir);
  // A run killed while writing a checkpoint leaves its temp file (<stage>.ckpt.tmp.<pid>.<n>) behind.
  if (!opt.checkpoint_dir.empty()) remove_stale_temp_files(opt.checkpoint_dir, ".ckpt");
  const Subject subject(rt, cap.body, cap.betas, cfg);
  const QueryData& qc = subject.coarse();
  const QueryData& qf = subject.fine();
  const int J = subject.joints(), B = cfg.batch;
  const bool reproj = cfg.predicts_weights() && cfg.loss.reproj > 0;  // the fine stage's L_reproj needs b-hat
  std::vector<FrameStore> st;
  int total_frames = 0;
  for (int k = 0; k < n_out; ++k) {
    st.push_back(
        make_frame_store(rt, subject, caps[k].frames, cfg.scan_points, cfg.seed + k, cfg.needs_coarse(), reproj));
    total_frames += st.back().frames();
  }
  const std::string hash = training_hash(cfg, caps, names);
  TrainResult result;
  const auto phases = training_phases(cfg, total_frames, qc.Q, qf.Q, J);
  auto phase_of = [&](const std::string& name) {
    for (size_t i = 0; i < phases.size(); ++i)
      if (phases[i].name == name) return static_cast<int>(i);
    return -1;
  };
  JobEstimate estimate(phases, start_time);
  Loop loop(rt, cfg, st, opt, hash, estimate);
  std::vector<Outfit> outfits(n_out);
  for (int k = 0; k < n_out; ++k) outfits[k].name = names[k];
  CodeLayout layout;

  // Coarse stage: x = b + s R_body r over the coarse queries, then canonical points at the fine queries.
  // One coarse network for all outfits, one z_coarse per outfit; each outfit's coarse points from its code.
  std::vector<float> coarse_params, coarse_state;
  std::vector<std::vector<float>> coarse_normals(n_out);  // fine.coarse_normal: each outfit's [3][Q]
  if (cfg.needs_coarse()) {
    CoarseNet cn(cfg);
    cn.allocate(rt);
    cn.bind(rt, qc, B);
    layout.coarse_off = cn.code_offset(), layout.coarse_n = cn.code_size();
    CodeBank bank(rt, cn.store(), cn.code_offset(), cn.code_size(),
                  initial_codes(rt, cn.store(), cn.code_offset(), cn.code_size(), n_out, cfg.seed));
    Stage stage(rt, cfg, subject, std::make_unique<CoarseStageNetwork>(rt, cn), coarse_stage_inputs(qc, B));
    StageRun run{"coarse",       cfg.coarse.epochs,  &stage,  &cn.store(), cn.code_offset(),
                 cn.code_size(), phase_of("coarse"), nullptr, {}};
    if (n_out > 1) run.bank = &bank;
    if (!loop.run(run, result.history)) return result;
    cn.bind(rt, qf, 1);
    for (int k = n_out - 1; k >= 0; --k) {  // ends with outfit 0's code in the store
      if (n_out > 1) bank.load_code(rt, k);
      auto shape = cn.canonical_shape(rt, qf, cfg.transf_scaling, cfg.coarse_normal_input(), cfg.coarse_normal_near(),
                                      cfg.fine.base_near, cfg.fine.base_near_torso != 0);
      outfits[k].coarse_points = std::move(shape.points);
      coarse_normals[k] = std::move(shape.normals);
      const auto p = cn.store().get(rt);
      outfits[k].z_coarse.assign(p.begin() + cn.code_offset(), p.begin() + cn.code_offset() + cn.code_size());
    }
    coarse_params = cn.store().get(rt);  // kept so the coarse shape can be queried at new surface points
    coarse_state = cn.store().get_state(rt);
  }
  const auto& base0 = outfits[0].coarse_points;
  Buffer base = base0.empty() ? Buffer::from(rt, qf.bhat) : Buffer::from(rt, base0);

  // The pre-diffused field: fixed weights (ablation b) or the L_LBS target at each outfit's base points.
  const bool need_field = cfg.needs_field();
  Buffer w_field;
  const int field_phase = phase_of("field");
  if (field_phase >= 0) loop.report_phase("field", field_phase, 0);
  // fine.lbs_pin: each outfit's freedom of the LBS network at its base points
  const bool pin = cfg.pins_lbs();
  std::vector<Buffer> freedom(static_cast<size_t>(n_out));
  if (need_field) {
    const field::LbsField fld = build_field(rt, cap.body, cfg);
    for (int k = n_out - 1; k >= 0; --k) {  // ends with outfit 0's weights in w_field
      if (!outfits[k].coarse_points.empty()) base.write(rt, outfits[k].coarse_points.data(), base.bytes());
      query_field(rt, fld, cfg, qf, base, w_field, pin ? &freedom[k] : nullptr);
      outfits[k].w_field = w_field.to_vector(rt);
    }
  }
  const Buffer* freedom0 = pin ? &freedom[0] : nullptr;

  // Fine stage: shared UNet, decoder and LBS network, one z_fine per outfit.
  FineNet fn(cfg, J);
  fn.allocate(rt);
  // The warm-up's inputs and target are the same in every frame, so it runs bound to one frame (the
  // same mean-squared gradient as on B copies, at 1/B the cost); then the fine stage's bind.
  const bool warm_up = cfg.predicts_weights() && need_field && cfg.fine.lbs_warmup_steps > 0;
  fn.bind(rt, qf, warm_up ? 1 : B, /*cache_geometry=*/false, need_field ? &w_field : nullptr, freedom0);
  layout.fine_off = fn.code_offset(), layout.fine_n = fn.code_size();
  CodeBank bank(rt, fn.store(), fn.code_offset(), fn.code_size(),
                initial_codes(rt, fn.store(), fn.code_offset(), fn.code_size(), n_out, cfg.seed + 1));
  if (warm_up) {  // on outfit 0's code
    const double rmse = fn.warmup_lbs(rt, w_field, cfg.fine.lbs_warmup_steps, kLbsWarmupLr);
    result.history["lbs_warmup_rmse"] = rmse;
    fn.bind(rt, qf, B, /*cache_geometry=*/false, &w_field, freedom0);
  }
  Buffer normals;  // the decoder's normal input under fine.coarse_normal (the active outfit's)
  if (cfg.coarse_normal_input()) {
    normals = Buffer::from(rt, coarse_normals[0]);
    fn.set_query_normals(rt, normals);
  }
  if (field_phase >= 0) loop.report_phase("field", field_phase, 1);
  Stage stage(rt, cfg, subject, std::make_unique<FineStageNetwork>(rt, fn),
              fine_stage_inputs(cfg, qf, B, base, need_field ? &w_field : nullptr));
  StageRun run{"fine",         cfg.fine.epochs,  &stage,  &fn.store(), fn.code_offset(),
               fn.code_size(), phase_of("fine"), nullptr, {}};
  // Every outfit's base points and field weights stay on the device; an outfit change copies them there.
  std::vector<Buffer> outfit_base, outfit_field, outfit_normals;
  if (n_out > 1) {
    for (int k = 0; k < n_out; ++k) {
      const Outfit& o = outfits[k];
      outfit_base.push_back(o.coarse_points.empty() ? Buffer() : Buffer::from(rt, o.coarse_points));
      outfit_field.push_back(need_field ? Buffer::from(rt, o.w_field) : Buffer());
      outfit_normals.push_back(normals ? Buffer::from(rt, coarse_normals[k]) : Buffer());
    }
    run.bank = &bank;
    run.outfit_data = [&](int k) {
      if (outfit_base[k]) copy_device(rt, outfit_base[k].mem(), 0, base.mem(), 0, base.bytes());
      if (outfit_normals[k]) fn.set_query_normals(rt, outfit_normals[k]);
      if (need_field) {
        copy_device(rt, outfit_field[k].mem(), 0, w_field.mem(), 0, w_field.bytes());
        stage.refresh_lbs_target(rt);
        fn.set_lbs_prior(rt, w_field, pin ? &freedom[k] : nullptr);
      }
    };
  }
  if (!loop.run(run, result.history)) return result;
  for (int k = n_out - 1; k >= 0; --k) {
    if (n_out > 1) bank.load_code(rt, k);
    const auto p = fn.store().get(rt);
    outfits[k].z_fine.assign(p.begin() + fn.code_offset(), p.begin() + fn.code_offset() + fn.code_size());
  }

  Avatar& a = result.avatar;
  a.config = cfg;
  a.body_spec = body_spec;
  if (!cap.betas.empty()) a.body_spec["betas"] = cap.betas;
  a.params = fn.store().get(rt);
  a.state = fn.store().get_state(rt);
  a.coarse_points = outfits[0].coarse_points;
  a.coarse_params = coarse_params;
  a.coarse_state = coarse_state;
  a.w_field = outfits[0].w_field;
  a.query_face = qf.set.face;
  a.query_bary = qf.set.bary;
  a.outfits = std::move(outfits);
  a.outfit = 0;
  a.code_layout = layout;
  nlohmann::json frames = nlohmann::json::object();
  for (int k = 0; k < n_out; ++k) frames[names[k]] = caps[k].frames.size();
  a.meta = {{"history", result.history},
            {"train_frames", total_frames},
            {"outfit_train_frames", frames},
            {"queries", qf.Q},
            {"coarse_queries", qc.Q}};
  result.finished = true;
  return result;
}

}  // namespace skirt::model
