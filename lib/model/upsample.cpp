// upsample.cpp: point weights and weighted surface sampling of the adaptive upsampling.
#include "model/upsample.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "base/error.hpp"
#include "base/rng.hpp"

namespace skirt::model {

void validate(const UpsampleOptions& o) {
  require(o.loops >= 0 && o.loops <= 8, ErrorCode::kInvalidArgument, "upsampling: loops must be in [0, 8]");
  require(o.samples >= 0 && o.samples <= 1000000, ErrorCode::kInvalidArgument,
          "upsampling: samples must be in [0, 1000000] (0: automatic)");
  require(std::isfinite(o.temperature) && o.temperature > 0 && std::isfinite(o.threshold_std) && std::isfinite(o.z_max),
          ErrorCode::kInvalidArgument, "upsampling: temperature must be positive and the bounds finite");
}

int first_loop_samples(int base_points, const UpsampleOptions& o) {
  if (o.samples > 0) return o.samples;
  // The reference adds 5000 points to its 47,911 queries; keep that ratio at other query counts.
  return std::max(1, static_cast<int>(std::lround(base_points * (5000.0 / 47911.0))));
}

int upsampled_max_points(int base_points, const UpsampleOptions& o) {
  const int s = first_loop_samples(base_points, o);
  long long n = base_points;
  for (int l = 0; l < o.loops; ++l) n += s / (l + 1);
  return static_cast<int>(n);
}

std::vector<float> upsample_point_weights(const std::vector<float>& radius, const UpsampleOptions& o) {
  std::vector<float> w(radius.size(), 0.f);
  if (radius.size() < 2) return w;
  double s = 0, s2 = 0;
  for (float r : radius) s += r, s2 += double(r) * r;
  const double n = static_cast<double>(radius.size());
  const double mean = s / n, var = std::max(0.0, (s2 - s * s / n) / (n - 1));  // unbiased, as torch.std
  const double sd = std::sqrt(var);
  if (!(sd > 0)) return w;
  for (size_t i = 0; i < radius.size(); ++i) {
    if (radius[i] < mean + o.threshold_std * sd) continue;
    const double z = std::min((radius[i] - mean) / sd, double(o.z_max));
    w[i] = static_cast<float>(std::exp2(z / o.temperature));
  }
  return w;
}

SurfaceSamples sample_weighted_faces(const body::BodyModel& body, const std::vector<int>& point_face,
                                     const std::vector<float>& point_weight, int count, uint32_t seed) {
  require(point_face.size() == point_weight.size(), ErrorCode::kInvalidSize,
          "upsampling: one weight per point is needed");
  const int F = body.num_faces();
  std::vector<double> wsum(F, 0.0);
  std::vector<int> n(F, 0);
  for (size_t i = 0; i < point_face.size(); ++i) {
    const int f = point_face[i];
    require(f >= 0 && f < F, ErrorCode::kInvalidValue, "upsampling: face index out of range");
    wsum[f] += point_weight[i];
    ++n[f];
  }
  std::vector<double> prob(F, 0.0);
  double total = 0;
  const auto& v = body.vertices;
  for (int f = 0; f < F; ++f) {
    if (n[f] == 0 || wsum[f] <= 0) continue;
    const float* a = &v[3 * static_cast<size_t>(body.faces[3 * f])];
    const float* b = &v[3 * static_cast<size_t>(body.faces[3 * f + 1])];
    const float* c = &v[3 * static_cast<size_t>(body.faces[3 * f + 2])];
    const double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double cx = e1[1] * e2[2] - e1[2] * e2[1], cy = e1[2] * e2[0] - e1[0] * e2[2],
                 cz = e1[0] * e2[1] - e1[1] * e2[0];
    prob[f] = 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz) * (wsum[f] / n[f]);
    total += prob[f];
  }
  SurfaceSamples out;
  if (!(total > 0) || count <= 0) return out;
  // The portable RNG (std's distributions differ between standard libraries); faces by inverting the
  // cumulative probabilities.
  Rng g(seed);
  std::vector<double> cum(prob.size());
  std::partial_sum(prob.begin(), prob.end(), cum.begin());
  out.face.resize(count);
  out.bary.resize(3 * static_cast<size_t>(count));
  for (int s = 0; s < count; ++s) {
    const double t = double(g.uniform()) * cum.back();
    const size_t f = std::upper_bound(cum.begin(), cum.end(), t) - cum.begin();
    out.face[s] = static_cast<int>(std::min(f, cum.size() - 1));
    // Uniform in the triangle: fold the unit square's upper half back.
    float r1 = g.uniform(), r2 = g.uniform();
    if (r1 + r2 > 1.f) r1 = 1.f - r1, r2 = 1.f - r2;
    out.bary[3 * s] = 1.f - r1 - r2;
    out.bary[3 * s + 1] = r1;
    out.bary[3 * s + 2] = r2;
  }
  return out;
}

}  // namespace skirt::model
