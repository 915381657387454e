// nn_reference.cpp: FLANN kd-tree wrapper and brute-force CPU nearest neighbours.
#include "geometry/nn_reference.hpp"

#include <algorithm>
#include <cmath>
#include <flann/flann.hpp>
#include <limits>
#include <string>
#include <utility>

#include "base/error.hpp"

namespace skirt::geometry {

struct FlannIndex::Impl {
  std::vector<float> data;
  std::unique_ptr<flann::KDTreeSingleIndex<flann::L2_Simple<float>>> index;
};

FlannIndex::FlannIndex(const std::vector<float>& xyz, int leaf_size) : impl_(new Impl) {
  require(!xyz.empty() && xyz.size() % 3 == 0, ErrorCode::kInvalidSize,
          "FlannIndex: need a non-empty [n][3] point array, got " + std::to_string(xyz.size()) + " floats");
  impl_->data = xyz;
  n_ = xyz.size() / 3;
  flann::Matrix<float> m(impl_->data.data(), n_, 3);
  impl_->index.reset(
      new flann::KDTreeSingleIndex<flann::L2_Simple<float>>(m, flann::KDTreeSingleIndexParams(leaf_size)));
  impl_->index->buildIndex();
}

FlannIndex::~FlannIndex() = default;

void FlannIndex::knn(const std::vector<float>& queries, int k, std::vector<int>& idx, std::vector<float>& d2,
                     int threads) const {
  require(queries.size() % 3 == 0, ErrorCode::kInvalidSize, "FlannIndex::knn: queries are not [n][3]");
  require(k >= 1 && static_cast<size_t>(k) <= n_, ErrorCode::kInvalidSize,
          "FlannIndex::knn: k = " + std::to_string(k) + " for " + std::to_string(n_) + " points");
  const size_t nq = queries.size() / 3;
  idx.assign(nq * k, -1);
  d2.assign(nq * k, 0.f);
  if (nq == 0) return;
  std::vector<size_t> ids(nq * k);
  flann::Matrix<float> q(const_cast<float*>(queries.data()), nq, 3);
  flann::Matrix<size_t> mi(ids.data(), nq, k);
  flann::Matrix<float> md(d2.data(), nq, k);
  flann::SearchParams params(-1, 0.f);  // unlimited checks, eps 0: exact
  params.cores = threads;
  impl_->index->knnSearch(q, mi, md, k, params);
  for (size_t i = 0; i < ids.size(); ++i) idx[i] = static_cast<int>(ids[i]);
}

void nearest_brute_cpu(const std::vector<float>& targets, const std::vector<float>& queries, std::vector<int>& idx,
                       std::vector<float>& d2) {
  require(!targets.empty() && targets.size() % 3 == 0 && queries.size() % 3 == 0, ErrorCode::kInvalidSize,
          "nearest_brute_cpu: need non-empty [n][3] arrays");
  const size_t nt = targets.size() / 3, nq = queries.size() / 3;
  idx.assign(nq, -1);
  d2.assign(nq, 0.f);
  for (size_t i = 0; i < nq; ++i) {
    double best = std::numeric_limits<double>::infinity();
    int bi = -1;
    for (size_t j = 0; j < nt; ++j) {
      double d = 0;
      for (int c = 0; c < 3; ++c) {
        const double e = static_cast<double>(targets[3 * j + c]) - queries[3 * i + c];
        d += e * e;
      }
      if (d < best) {
        best = d;
        bi = static_cast<int>(j);
      }
    }
    idx[i] = bi;
    d2[i] = static_cast<float>(best);
  }
}

std::vector<float> knn_radius_cpu(const std::vector<float>& points, int k) {
  const size_t n = points.size() / 3;
  require(k >= 2 && n >= static_cast<size_t>(k), ErrorCode::kInvalidSize,
          "knn_radius_cpu: need k >= 2 and at least k points");
  std::vector<float> out(n);
  std::vector<double> d(n);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      double s = 0;
      for (int c = 0; c < 3; ++c) {
        const double e = static_cast<double>(points[3 * j + c]) - points[3 * i + c];
        s += e * e;
      }
      d[j] = s;
    }
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    double r = 0;
    for (int m = 1; m < k; ++m) r += std::sqrt(d[m]);
    out[i] = static_cast<float>(r / (k - 1));
  }
  return out;
}

}  // namespace skirt::geometry
