// loss_reference.cpp: double-precision CPU references of the geometry losses and metrics.
#include "geometry/loss_reference.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "geometry/nn_reference.hpp"

namespace skirt::geometry {

namespace {

// Per-frame sums and the reduction's divisors: value and the factor d(term)/d(point value).
struct Reducer {
  Reducer(const std::vector<size_t>& counts, double comp, Reduction red) : n(counts), comp(comp), red(red) {
    sums.assign(n.size(), 0.0);
    for (size_t c : n) total += c;
  }
  double factor(size_t f) const {
    return red == Reduction::kMeanOverPoints ? 1.0 / (static_cast<double>(total) * comp)
                                             : 1.0 / (static_cast<double>(n.size()) * n[f] * comp);
  }
  void finish(RefTerm& t) const {
    double all = 0, means = 0;
    t.per_frame.clear();
    for (size_t f = 0; f < n.size(); ++f) {
      const double m = sums[f] / (static_cast<double>(n[f]) * comp);
      t.per_frame.push_back(m);
      all += sums[f];
      means += m;
    }
    t.value = red == Reduction::kMeanOverPoints ? all / (static_cast<double>(total) * comp) : means / n.size();
  }
  std::vector<size_t> n;
  double comp;
  Reduction red;
  size_t total = 0;
  std::vector<double> sums;
};

std::vector<size_t> counts_of(const HostFrames& x, int channels) {
  std::vector<size_t> c;
  for (const auto& f : x) c.push_back(f.size() / channels);
  return c;
}

double weight_at(const HostFrames* w, size_t f, size_t i) { return w ? (*w)[f][i] : 1.0; }

void zero_grad(RefTerm& t, const HostFrames& like) {
  t.grad.resize(like.size());
  for (size_t f = 0; f < like.size(); ++f) t.grad[f].assign(like[f].size(), 0.0);
}

// Like the kernels: a nearest index outside the other frame makes the term NaN (and adds no gradient).
bool index_ok(int k, size_t n) { return k >= 0 && static_cast<size_t>(k) < n; }

double sgn(double x) { return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0); }

}  // namespace

RefTerm s2m_ref(const HostFrames& scan, const HostFrames& pred, const HostIndex& nn, const HostFrames* w,
                Reduction red) {
  RefTerm t;
  zero_grad(t, pred);
  Reducer r(counts_of(scan, 3), 1.0, red);
  for (size_t f = 0; f < scan.size(); ++f)
    for (size_t j = 0; j < r.n[f]; ++j) {
      if (!index_ok(nn[f][j], pred[f].size() / 3)) {
        r.sums[f] += NAN;
        continue;
      }
      const size_t p = static_cast<size_t>(nn[f][j]);
      double s = 0, d[3];
      for (int c = 0; c < 3; ++c) {
        d[c] = static_cast<double>(pred[f][3 * p + c]) - scan[f][3 * j + c];
        s += d[c] * d[c];
      }
      const double wj = weight_at(w, f, j);
      r.sums[f] += wj * s;
      for (int c = 0; c < 3; ++c) t.grad[f][3 * p + c] += 2.0 * wj * d[c] * r.factor(f);
    }
  r.finish(t);
  return t;
}

RefTerm m2s_plane_ref(const HostFrames& pred, const HostFrames& scan, const HostFrames& scan_n, const HostIndex& nn,
                      const HostFrames* w, Reduction red) {
  RefTerm t;
  zero_grad(t, pred);
  Reducer r(counts_of(pred, 3), 1.0, red);
  for (size_t f = 0; f < pred.size(); ++f)
    for (size_t i = 0; i < r.n[f]; ++i) {
      if (!index_ok(nn[f][i], scan[f].size() / 3)) {
        r.sums[f] += NAN;
        continue;
      }
      const size_t q = static_cast<size_t>(nn[f][i]);
      double res = 0;
      for (int c = 0; c < 3; ++c)
        res += (static_cast<double>(scan[f][3 * q + c]) - pred[f][3 * i + c]) * scan_n[f][3 * q + c];
      const double wi = weight_at(w, f, i);
      r.sums[f] += wi * res * res;
      for (int c = 0; c < 3; ++c) t.grad[f][3 * i + c] = -2.0 * wi * res * scan_n[f][3 * q + c] * r.factor(f);
    }
  r.finish(t);
  return t;
}

RefTerm normal_l1_ref(const HostFrames& pn, const HostFrames& scan_n, const HostIndex& nn, const HostFrames* w,
                      Reduction red) {
  RefTerm t;
  zero_grad(t, pn);
  Reducer r(counts_of(pn, 3), 3.0, red);
  for (size_t f = 0; f < pn.size(); ++f)
    for (size_t i = 0; i < r.n[f]; ++i) {
      if (!index_ok(nn[f][i], scan_n[f].size() / 3)) {
        r.sums[f] += NAN;
        continue;
      }
      const size_t q = static_cast<size_t>(nn[f][i]);
      const double wi = weight_at(w, f, i);
      for (int c = 0; c < 3; ++c) {
        const double e = static_cast<double>(pn[f][3 * i + c]) - scan_n[f][3 * q + c];
        r.sums[f] += wi * std::fabs(e);
        t.grad[f][3 * i + c] = wi * sgn(e) * r.factor(f);
      }
    }
  r.finish(t);
  return t;
}

RefTerm mean_square_ref(const HostFrames& x, int channels, bool per_component, const HostFrames* w, Reduction red) {
  RefTerm t;
  zero_grad(t, x);
  Reducer r(counts_of(x, channels), per_component ? channels : 1.0, red);
  for (size_t f = 0; f < x.size(); ++f)
    for (size_t i = 0; i < r.n[f]; ++i) {
      const double wi = weight_at(w, f, i);
      for (int c = 0; c < channels; ++c) {
        const double e = x[f][i * channels + c];
        r.sums[f] += wi * e * e;
        t.grad[f][i * channels + c] = 2.0 * wi * e * r.factor(f);
      }
    }
  r.finish(t);
  return t;
}

RefTerm mean_norm_pow_ref(const HostFrames& x, int channels, double p, const HostFrames* w, Reduction red) {
  RefTerm t;
  zero_grad(t, x);
  Reducer r(counts_of(x, channels), 1.0, red);
  for (size_t f = 0; f < x.size(); ++f)
    for (size_t i = 0; i < r.n[f]; ++i) {
      const double wi = weight_at(w, f, i);
      double s = 0;
      for (int c = 0; c < channels; ++c) s += double(x[f][i * channels + c]) * x[f][i * channels + c];
      const double n = std::sqrt(s);
      r.sums[f] += wi * std::pow(n, p);
      if (n > 0)
        for (int c = 0; c < channels; ++c)
          t.grad[f][i * channels + c] = wi * p * std::pow(n, p - 2) * x[f][i * channels + c] * r.factor(f);
    }
  r.finish(t);
  return t;
}

RefTerm mean_abs_ref(const HostFrames& a, const HostFrames& b, int channels, const HostFrames* w, Reduction red) {
  RefTerm t;
  zero_grad(t, a);
  Reducer r(counts_of(a, channels), channels, red);
  for (size_t f = 0; f < a.size(); ++f)
    for (size_t i = 0; i < r.n[f]; ++i) {
      const double wi = weight_at(w, f, i);
      for (int c = 0; c < channels; ++c) {
        const double e = static_cast<double>(a[f][i * channels + c]) - b[f][i * channels + c];
        r.sums[f] += wi * std::fabs(e);
        t.grad[f][i * channels + c] = wi * sgn(e) * r.factor(f);
      }
    }
  r.finish(t);
  return t;
}

RefTerm latent_l2_ref(const std::vector<float>& z) {
  RefTerm t;
  t.grad.assign(1, std::vector<double>(z.size()));
  double s = 0;
  for (size_t i = 0; i < z.size(); ++i) {
    s += static_cast<double>(z[i]) * z[i];
    t.grad[0][i] = 2.0 * z[i] / static_cast<double>(z.size());
  }
  t.value = s / static_cast<double>(z.size());
  t.per_frame = {t.value};
  return t;
}

HostIndex nearest_ref(const HostFrames& targets, const HostFrames& queries) {
  require(targets.size() == queries.size(), ErrorCode::kInvalidSize, "nearest_ref: frame counts differ");
  HostIndex out(targets.size());
  for (size_t f = 0; f < targets.size(); ++f) {
    std::vector<float> d2;
    nearest_brute_cpu(targets[f], queries[f], out[f], d2);
  }
  return out;
}

HostFrames adaptive_weights_ref(const HostFrames& radii, bool binary) {
  // Mean and unbiased std of the values of frames [f0, f1).
  auto stats = [&](size_t f0, size_t f1, double& mean, double& sd) {
    double sum = 0;
    size_t n = 0;
    for (size_t f = f0; f < f1; ++f)
      for (float d : radii[f]) sum += d, ++n;
    mean = n ? sum / n : 0.0;
    double ss = 0;
    for (size_t f = f0; f < f1; ++f)
      for (float d : radii[f]) ss += (d - mean) * (d - mean);
    sd = n > 1 ? std::sqrt(ss / (n - 1)) : 0.0;
  };
  double mean, sd;
  stats(0, radii.size(), mean, sd);
  HostFrames w(radii.size());
  for (size_t f = 0; f < radii.size(); ++f) {
    double mean_f, sd_f;
    stats(f, f + 1, mean_f, sd_f);
    for (float d : radii[f]) {
      if (d < mean + sd) {
        w[f].push_back(1.f);
      } else if (binary) {
        w[f].push_back(0.f);
      } else {
        const double z = sd_f > 0 ? std::fmin((d - mean_f) / sd_f, 20.0) : 0.0;
        w[f].push_back(static_cast<float>(std::exp2(-0.5 * z)));
      }
    }
  }
  return w;
}

MetricsRef metrics_ref(const HostFrames& pred, const HostFrames& pred_n, const HostFrames& scan,
                       const HostFrames& scan_n) {
  const HostIndex s2p = nearest_ref(pred, scan), p2s = nearest_ref(scan, pred);
  const RefTerm s = s2m_ref(scan, pred, s2p, nullptr, Reduction::kMeanOfFrameMeans);
  const RefTerm m = m2s_plane_ref(pred, scan, scan_n, p2s, nullptr, Reduction::kMeanOfFrameMeans);
  const RefTerm n = normal_l1_ref(pred_n, scan_n, p2s, nullptr, Reduction::kMeanOfFrameMeans);
  MetricsRef out;
  out.s2m = s.value;
  out.m2s = m.value;
  out.cd = s.value + m.value;
  out.nml = n.value;
  for (size_t f = 0; f < pred.size(); ++f) {
    out.cd_frames.push_back(s.per_frame[f] + m.per_frame[f]);
    out.nml_frames.push_back(n.per_frame[f]);
  }
  return out;
}

}  // namespace skirt::geometry
