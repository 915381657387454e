// lbs_field.cpp: LbsField build (diffusion + smoother), cache lookup and store, save/load, queries.
#include "field/lbs_field.hpp"

#include <filesystem>

#include "base/clock.hpp"
#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "base/sha256.hpp"
#include "field/diffusion.hpp"
#include "field/field_file.hpp"
#include "field/field_query.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"

namespace skirt::field {
namespace {

template <class T>
void hash_vec(Sha256& h, const std::vector<T>& v) {
  const uint64_t n = v.size();
  h.update(&n, sizeof(n));
  if (!v.empty()) h.update(v.data(), v.size() * sizeof(T));
}
template <class T>
void hash_pod(Sha256& h, const T& x) {
  h.update(&x, sizeof(T));
}

std::string resolve_cache_dir(Runtime& rt, const FieldConfig& cfg) {
  if (cfg.cache_dir == "off") return "";
  if (!cfg.cache_dir.empty()) return cfg.cache_dir;
  const std::string base = rt.cache_dir();
  return base.empty() ? "" : base + "/field";
}

}  // namespace

std::string LbsField::cache_key(const body::BodyModel& body, const FieldConfig& cfg) {
  Sha256 h;
  h.update(std::string("skirt-lbs-field v2"));  // bump when the algorithm changes the result
  hash_pod(h, body.num_vertices);
  hash_pod(h, body.num_joints);
  hash_vec(h, body.vertices);
  hash_vec(h, body.faces);
  hash_vec(h, body.weights);
  for (int k = 0; k < 3; ++k) hash_pod(h, cfg.grid.lo[k]), hash_pod(h, cfg.grid.hi[k]), hash_pod(h, cfg.grid.n[k]);
  const int smooth = cfg.smooth ? 1 : 0;
  hash_pod(h, smooth);
  if (cfg.smooth) {  // energy_every only changes the report, so it is not part of the key
    const SmootherConfig& s = cfg.smoother;
    hash_pod(h, s.levels);
    const int inside = s.anchor_inside ? 1 : 0;
    hash_pod(h, inside);
    hash_pod(h, s.anchor_distance);
    hash_pod(h, s.fidelity);
    hash_pod(h, s.tolerance);
    hash_pod(h, s.max_passes);
    hash_pod(h, s.project_every);
    hash_pod(h, s.check_every);
  }
  return h.hex();
}

LbsField LbsField::build(Runtime& rt, const body::BodyModel& body, const FieldConfig& cfg, FieldBuildReport* report) {
  const double t0 = now_seconds();
  cfg.grid.validate("LbsField::build");
  FieldBuildReport rep;
  const std::string key = cache_key(body, cfg);
  const std::string dir = resolve_cache_dir(rt, cfg);
  if (!dir.empty()) {
    rep.cache_path = dir + "/lbs_field_" + key.substr(0, 32) + ".bin";
    if (std::filesystem::exists(rep.cache_path)) {
      try {
        LbsField f = load(rep.cache_path);
        if (f.key_ == key && f.num_joints_ == body.num_joints && f.grid_.n == cfg.grid.n) {
          rep.from_cache = true;
          rep.total_seconds = now_seconds() - t0;
          if (report) *report = rep;
          return f;
        }
        rep.cache_note = rep.cache_path + ": key or shape does not match; rebuilding";
      } catch (const Error& e) {
        rep.cache_note = std::string(e.what()) + "; rebuilding";  // damaged files fall back to a rebuild
      }
    } else {
      rep.cache_note = "no cached file";
    }
  }
  const double td = now_seconds();
  DiffusedField nn = diffuse_weights(body, cfg.grid, ClosestSearch::kBvh, cfg.threads);
  rep.diffusion_seconds = now_seconds() - td;
  LbsField f;
  f.grid_ = cfg.grid;
  f.num_joints_ = body.num_joints;
  f.key_ = key;
  if (cfg.smooth) {
    const double ts = now_seconds();
    f.weights_ = smooth_field(rt, nn, cfg.smoother, &rep.smoother);
    rep.smoothing_seconds = now_seconds() - ts;
  } else {
    f.weights_ = std::move(nn.weights);
  }
  if (!rep.cache_path.empty()) {
    try {
      make_dirs(dir);
      f.save(rep.cache_path);
    } catch (const Error& e) {
      rep.cache_note += std::string("; could not store: ") + e.what();  // a read-only cache is not fatal
    }
  }
  rep.total_seconds = now_seconds() - t0;
  if (report) *report = rep;
  return f;
}

void LbsField::save(const std::string& path) const {
  require(!empty(), ErrorCode::kInvalidArgument, path + ": cannot save an empty LbsField");
  FieldFile file;
  file.grid = grid_;
  file.num_joints = num_joints_;
  file.key = key_;
  file.weights = weights_;
  write_field_file(path, file);
}

LbsField LbsField::load(const std::string& path) {
  FieldFile file = read_field_file(path);
  LbsField f;
  f.grid_ = file.grid;
  f.num_joints_ = file.num_joints;
  f.key_ = file.key;
  f.weights_ = std::move(file.weights);
  return f;
}

void LbsField::query_host(const float* points, int n, int n_pad, float* out) const {
  require(!empty(), ErrorCode::kInvalidArgument, "LbsField::query_host: the field is empty");
  query_field_host(grid_, num_joints_, weights_.data(), points, n, n_pad, out);
}

void LbsField::query(Runtime& rt, cl_mem points, int n, int n_pad, cl_mem out) const {
  require(!empty(), ErrorCode::kInvalidArgument, "LbsField::query: the field is empty");
  if (!device_ || device_context_ != rt.context()) {
    device_ = std::make_shared<Buffer>(Buffer::from(rt, weights_));
    device_context_ = rt.context();
  }
  query_field_device(rt, grid_, num_joints_, device_->mem(), points, n, n_pad, out);
}

}  // namespace skirt::field
