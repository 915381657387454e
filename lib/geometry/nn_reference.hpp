// nn_reference.hpp: CPU nearest-neighbour references: FLANN's exact kd-tree (KDTreeSingleIndex, the
// baseline the device grid is measured against) and a plain brute force in double precision.
// Point sets are host arrays of interleaved xyz ([n][3], size 3n).
#pragma once

#include <memory>
#include <vector>

namespace skirt::geometry {

// An exact FLANN kd-tree over one point set (copied: the index owns its data).
class FlannIndex {
 public:
  explicit FlannIndex(const std::vector<float>& xyz, int leaf_size = 10);
  ~FlannIndex();
  FlannIndex(const FlannIndex&) = delete;
  FlannIndex& operator=(const FlannIndex&) = delete;

  // The k nearest points of every query (row-major [queries][k]): indices and squared distances,
  // searched on `threads` cores (OpenMP).
  void knn(const std::vector<float>& queries, int k, std::vector<int>& idx, std::vector<float>& d2,
           int threads = 1) const;
  size_t size() const { return n_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  size_t n_ = 0;
};

// Nearest target of every query by brute force (distances in double, returned as float squared
// distances; ties go to the lower index).
void nearest_brute_cpu(const std::vector<float>& targets, const std::vector<float>& queries, std::vector<int>& idx,
                       std::vector<float>& d2);

// Mean Euclidean distance to neighbours 1..k-1 of the k nearest (self included), brute force.
std::vector<float> knn_radius_cpu(const std::vector<float>& points, int k = 5);

}  // namespace skirt::geometry
