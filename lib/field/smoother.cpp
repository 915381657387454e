// smoother.cpp: the coarse-to-fine Jacobi schedule of smoother.hpp, run by two interchangeable
// backends: the device (kernels/field_smooth.cl, separable box sums) and plain dense C++ loops.
#include "field/smoother.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <string>

#include "base/clock.hpp"
#include "base/error.hpp"
#include "field/field_query.hpp"
#include "field/smoother_device.hpp"
#include "runtime/buffer.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::field {
namespace {

// Trilinear sample of a scalar grid field at every voxel of dst (no renormalisation).
std::vector<float> resample_scalar(const GridSpec& src, const std::vector<float>& f, const GridSpec& dst) {
  std::vector<float> out(dst.voxels());
  auto locate = [&](int axis, float p, int& i0, float& t) {
    const float u = std::fmin(std::fmax((p - src.lo[axis]) / src.spacing(axis), 0.f), float(src.n[axis] - 1));
    i0 = std::min(static_cast<int>(std::floor(u)), src.n[axis] - 2);
    t = u - static_cast<float>(i0);
  };
  for (int z = 0; z < dst.n[2]; ++z)
    for (int y = 0; y < dst.n[1]; ++y)
      for (int x = 0; x < dst.n[0]; ++x) {
        int i[3];
        float t[3];
        locate(0, dst.coord(0, x), i[0], t[0]);
        locate(1, dst.coord(1, y), i[1], t[1]);
        locate(2, dst.coord(2, z), i[2], t[2]);
        float acc = 0.f;
        for (int c = 0; c < 8; ++c) {
          const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
          const float wgt = (dx ? t[0] : 1 - t[0]) * (dy ? t[1] : 1 - t[1]) * (dz ? t[2] : 1 - t[2]);
          acc += wgt * f[src.index(i[0] + dx, i[1] + dy, i[2] + dz)];
        }
        out[dst.index(x, y, z)] = acc;
      }
  return out;
}

void check_config(const DiffusedField& nn, const SmootherConfig& cfg) {
  nn.grid.validate("smooth_field");
  require(nn.num_joints > 0 && nn.weights.size() == nn.grid.voxels() * nn.num_joints &&
              nn.distance.size() == nn.grid.voxels(),
          ErrorCode::kInvalidSize, "smooth_field: diffused field arrays do not match its grid and joint count");
  require(nn.grid.voxels() * nn.num_joints < (size_t(1) << 31), ErrorCode::kInvalidSize,
          "smooth_field: grid too large (J * voxels must stay below 2^31)");
  require(cfg.levels >= 1 && cfg.levels <= 8, ErrorCode::kInvalidArgument, "smooth_field: levels must be in [1, 8]");
  require(cfg.anchor_distance >= 0.f && std::isfinite(cfg.anchor_distance), ErrorCode::kInvalidArgument,
          "smooth_field: anchor_distance must be finite and >= 0");
  require(!cfg.anchor_inside || nn.inside.size() == nn.grid.voxels(), ErrorCode::kInvalidSize,
          "smooth_field: anchor_inside needs the diffused field's inside mask");
  require(cfg.fidelity >= 0.f && cfg.fidelity < 1.f, ErrorCode::kInvalidArgument,
          "smooth_field: fidelity must be in [0, 1)");
  require(cfg.tolerance >= 0.f && std::isfinite(cfg.tolerance), ErrorCode::kInvalidArgument,
          "smooth_field: tolerance must be finite and >= 0");
  require(cfg.max_passes >= 0 && cfg.energy_every >= 0 && cfg.project_every >= 1 && cfg.check_every >= 1,
          ErrorCode::kInvalidArgument,
          "smooth_field: max_passes, energy_every >= 0 and project_every, check_every >= 1 required");
}

// One level's inputs: anchor = beta * W_nn per joint, keep = 1 - beta per voxel.
struct LevelInputs {
  GridSpec grid;
  std::vector<float> anchor, keep;
};

// beta = 1 where pinned[v], else `free_beta`.
LevelInputs level_inputs(const GridSpec& g, int J, const std::vector<float>& wnn, const std::vector<uint8_t>& pinned,
                         float free_beta) {
  LevelInputs in;
  in.grid = g;
  const size_t nvox = g.voxels();
  in.keep.resize(nvox);
  in.anchor.resize(nvox * J);
  for (size_t v = 0; v < nvox; ++v) {
    const float beta = pinned[v] ? 1.f : free_beta;
    in.keep[v] = 1.f - beta;
    for (int j = 0; j < J; ++j) in.anchor[j * nvox + v] = beta * wnn[j * nvox + v];
  }
  return in;
}

// The operations a backend provides for one level.
struct Backend {
  std::function<void(const LevelInputs&, const std::vector<float>&)> begin;  // upload inputs and start field
  std::function<void(const std::vector<float>&)> restart;                    // replace the field only
  std::function<float(bool)> pass;  // one pass; largest change when asked for (else -1)
  std::function<void()> project;
  std::function<double()> energy;
  std::function<std::vector<float>()> result;
  std::function<std::vector<float>(const GridSpec&, const std::vector<float>&, const GridSpec&)> resample;
};

std::vector<float> run_schedule(const DiffusedField& nn, const SmootherConfig& cfg, Backend& be,
                                SmootherReport* report) {
  check_config(nn, cfg);
  const double t0 = now_seconds();
  const int J = nn.num_joints;
  const std::vector<GridSpec> grids = smoother_grids(nn.grid, cfg.levels);
  std::vector<float> inside_f(nn.grid.voxels(), 0.f);
  if (cfg.anchor_inside)
    for (size_t v = 0; v < inside_f.size(); ++v) inside_f[v] = nn.inside[v] ? 1.f : 0.f;
  SmootherReport rep;
  std::vector<float> w;
  GridSpec prev;
  for (size_t l = 0; l < grids.size(); ++l) {
    const double tl = now_seconds();
    const GridSpec& g = grids[l];
    const bool fine = l + 1 == grids.size();
    // Coarse levels see the fine W_nn, distances and inside mask sampled at their voxels, and a band at
    // least half their cell diagonal wide so that the body stays visible in them.
    std::vector<float> wnn = fine ? nn.weights : be.resample(nn.grid, nn.weights, g);
    const std::vector<float> dist = fine ? nn.distance : resample_scalar(nn.grid, nn.distance, g);
    const std::vector<float> ins = fine ? inside_f : resample_scalar(nn.grid, inside_f, g);
    const float band = fine ? cfg.anchor_distance : std::max(cfg.anchor_distance, 0.5f * g.cell_diagonal());
    std::vector<uint8_t> pinned(g.voxels());
    for (size_t v = 0; v < pinned.size(); ++v) pinned[v] = dist[v] <= band || ins[v] >= 0.5f;
    // Lap scales with h^2, so g = beta / (1 - beta) grows by 4 per coarser level for the same length.
    const double gfine = cfg.fidelity / (1.0 - cfg.fidelity);
    const double gl = gfine * std::pow(4.0, static_cast<double>(grids.size() - 1 - l));
    const LevelInputs in = level_inputs(g, J, wnn, pinned, static_cast<float>(gl / (1.0 + gl)));
    be.begin(in, fine || l == 0 ? wnn : be.resample(prev, w, g));
    if (fine) {  // the paper's energy of W_nn itself, the figure the smoother is judged against
      rep.energy_before = be.energy();
      if (l > 0) be.restart(be.resample(prev, w, g));
    }
    SmootherLevel lv;
    lv.grid = g;
    lv.energy.emplace_back(0, be.energy());
    int p = 0;
    float change = 0.f;
    while (p < cfg.max_passes) {
      ++p;
      const bool check = p % cfg.check_every == 0 || p == cfg.max_passes;
      const float c = be.pass(check);
      if (check) change = c;
      if (p % cfg.project_every == 0) be.project();
      if (cfg.energy_every > 0 && p % cfg.energy_every == 0) lv.energy.emplace_back(p, be.energy());
      if (check && change < cfg.tolerance) break;
    }
    be.project();
    if (lv.energy.back().first != p) lv.energy.emplace_back(p, be.energy());
    lv.passes = p;
    lv.last_change = change;
    w = be.result();
    prev = g;
    lv.seconds = now_seconds() - tl;
    rep.levels.push_back(std::move(lv));
  }
  rep.energy_after = rep.levels.back().energy.back().second;
  rep.seconds = now_seconds() - t0;
  if (report) *report = std::move(rep);
  return w;
}

}  // namespace

std::vector<GridSpec> smoother_grids(const GridSpec& fine, int levels) {
  std::vector<GridSpec> grids{fine};
  for (int l = 1; l < levels; ++l) {
    GridSpec c = grids.back();
    bool shrunk = false;
    for (int k = 0; k < 3; ++k) {
      const int m = std::max((c.n[k] + 1) / 2, 4);
      shrunk |= m < c.n[k];
      c.n[k] = std::min(m, c.n[k]);
    }
    if (!shrunk) break;
    grids.push_back(c);
  }
  std::reverse(grids.begin(), grids.end());
  return grids;
}

// ---- plain C++ reference -------------------------------------------------------------------------

namespace {
// Dense 125-tap box sum with replicate padding at one voxel of channel `f` (x fastest).
inline float box_sum_dense(const GridSpec& g, const float* f, int x, int y, int z) {
  float s = 0.f;
  for (int c = -2; c <= 2; ++c) {
    const int zz = std::clamp(z + c, 0, g.n[2] - 1);
    for (int b = -2; b <= 2; ++b) {
      const int yy = std::clamp(y + b, 0, g.n[1] - 1);
      for (int a = -2; a <= 2; ++a) s += f[g.index(std::clamp(x + a, 0, g.n[0] - 1), yy, zz)];
    }
  }
  return s;
}
}  // namespace

namespace {
// Calls fn(i, mean) for every element i = j * voxels + v of w (joint j, voxel v), mean being the mean of
// the other 124 taps of v's 5x5x5 neighbourhood in joint j's field (replicate padding).
template <class Fn>
void for_each_mean124(const GridSpec& g, int J, const std::vector<float>& w, Fn&& fn) {
  const size_t nvox = g.voxels();
  for (int j = 0; j < J; ++j) {
    const float* f = w.data() + j * nvox;
    for (int z = 0; z < g.n[2]; ++z)
      for (int y = 0; y < g.n[1]; ++y)
        for (int x = 0; x < g.n[0]; ++x) {
          const size_t v = g.index(x, y, z);
          fn(j * nvox + v, (box_sum_dense(g, f, x, y, z) - f[v]) * (1.f / 124.f));
        }
  }
}
}  // namespace

float relax_pass_host(const GridSpec& g, int J, const std::vector<float>& w, const std::vector<float>& anchor,
                      const std::vector<float>& keep, std::vector<float>& out) {
  const size_t nvox = g.voxels();
  out.resize(w.size());
  float maxd = 0.f;
  for_each_mean124(g, J, w, [&](size_t i, float mean) {
    out[i] = keep[i % nvox] * mean + anchor[i];
    maxd = std::max(maxd, std::fabs(out[i] - w[i]));
  });
  return maxd;
}

void project_host(const GridSpec& g, int J, std::vector<float>& w) {
  const size_t nvox = g.voxels();
  for (size_t v = 0; v < nvox; ++v) {
    float sum = 0.f;
    for (int j = 0; j < J; ++j) sum += std::clamp(w[j * nvox + v], 0.f, 1.f);
    for (int j = 0; j < J; ++j) {
      float& x = w[j * nvox + v];
      x = sum > 0.f ? std::clamp(x, 0.f, 1.f) / sum : 1.f / static_cast<float>(J);
    }
  }
}

std::vector<float> laplacian_host(const GridSpec& g, int J, const std::vector<float>& w) {
  std::vector<float> lap(w.size());
  for_each_mean124(g, J, w, [&](size_t i, float mean) { lap[i] = w[i] - mean; });
  return lap;
}

double laplacian_energy_host(const GridSpec& g, int J, const std::vector<float>& w) {
  const std::vector<float> lap = laplacian_host(g, J, w);
  const size_t nvox = g.voxels();
  double e = 0.0;
  for (size_t v = 0; v < nvox; ++v) {
    double s = 0.0;
    for (int j = 0; j < J; ++j) s += double(lap[j * nvox + v]) * lap[j * nvox + v];
    e += std::sqrt(s);
  }
  return e / static_cast<double>(nvox);
}

std::vector<float> smooth_field_host(const DiffusedField& nn, const SmootherConfig& cfg, SmootherReport* report) {
  const int J = nn.num_joints;
  LevelInputs cur;
  std::vector<float> w, tmp;
  Backend be;
  be.begin = [&](const LevelInputs& in, const std::vector<float>& start) {
    cur = in;
    w = start;
  };
  be.restart = [&](const std::vector<float>& start) { w = start; };
  be.pass = [&](bool) {
    const float d = relax_pass_host(cur.grid, J, w, cur.anchor, cur.keep, tmp);
    w.swap(tmp);
    return d;
  };
  be.project = [&]() { project_host(cur.grid, J, w); };
  be.energy = [&]() { return laplacian_energy_host(cur.grid, J, w); };
  be.result = [&]() { return w; };
  be.resample = [&](const GridSpec& s, const std::vector<float>& f, const GridSpec& d) {
    return resample_field_host(s, J, f, d);
  };
  return run_schedule(nn, cfg, be, report);
}

// ---- device ----------------------------------------------------------------------------------------

namespace {

// Samples a field at every voxel centre of dst on the device: the query kernel with n_pad = voxels
// writes [J][voxels], which is exactly the field layout.
std::vector<float> resample_device(Runtime& rt, int J, const GridSpec& src, const std::vector<float>& f,
                                   const GridSpec& dst) {
  const size_t nvox = dst.voxels();
  std::vector<float> pts(3 * nvox);
  for (int z = 0; z < dst.n[2]; ++z)
    for (int y = 0; y < dst.n[1]; ++y)
      for (int x = 0; x < dst.n[0]; ++x) {
        const size_t v = dst.index(x, y, z);
        pts[v] = dst.coord(0, x);
        pts[nvox + v] = dst.coord(1, y);
        pts[2 * nvox + v] = dst.coord(2, z);
      }
  Buffer fb = Buffer::from(rt, f), pb = Buffer::from(rt, pts), ob(rt, nvox * J * sizeof(float));
  query_field_device(rt, src, J, fb.mem(), pb.mem(), static_cast<int>(nvox), static_cast<int>(nvox), ob.mem());
  return ob.to_vector(rt);
}

}  // namespace

std::vector<float> smooth_field(Runtime& rt, const DiffusedField& nn, const SmootherConfig& cfg,
                                SmootherReport* report) {
  const int J = nn.num_joints;
  DeviceRelaxer dev(rt, J);
  Backend be;
  be.begin = [&](const LevelInputs& in, const std::vector<float>& start) {
    dev.begin(in.grid, in.anchor, in.keep, start);
  };
  be.restart = [&](const std::vector<float>& start) { dev.restart(start); };
  be.pass = [&](bool check) {
    if (check) return dev.pass();
    dev.relax_async();
    return -1.f;
  };
  be.project = [&]() { dev.project(); };
  be.energy = [&]() { return dev.energy(); };
  be.result = [&]() { return dev.result(); };
  be.resample = [&](const GridSpec& s, const std::vector<float>& f, const GridSpec& d) {
    return resample_device(rt, J, s, f, d);
  };
  return run_schedule(nn, cfg, be, report);
}

double laplacian_energy_device(Runtime& rt, const GridSpec& g, int J, const std::vector<float>& w) {
  require(w.size() == g.voxels() * J, ErrorCode::kInvalidSize, "laplacian_energy_device: field size");
  DeviceRelaxer dev(rt, J);
  dev.begin(g, {}, {}, w);
  return dev.energy();
}

}  // namespace skirt::field
