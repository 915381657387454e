// triangle_bvh.cpp: median-split BVH build (longest centroid axis, leaves of <= 4 faces) and a
// nearest-first stack traversal that prunes boxes farther than the best distance found so far.
#include "field/triangle_bvh.hpp"

#include <algorithm>
#include <string>

#include "base/error.hpp"

namespace skirt::field {
namespace {
constexpr int kLeafSize = 4;

inline float box_dist2(const float* p, const float* lo, const float* hi) {
  float d2 = 0.f;
  for (int k = 0; k < 3; ++k) {
    const float d = p[k] < lo[k] ? lo[k] - p[k] : (p[k] > hi[k] ? p[k] - hi[k] : 0.f);
    d2 += d * d;
  }
  return d2;
}
}  // namespace

TriangleBvh::TriangleBvh(const std::vector<float>& vertices, const std::vector<int>& faces)
    : verts_(vertices), faces_(faces) {
  require(vertices.size() % 3 == 0, ErrorCode::kInvalidSize, "TriangleBvh: vertex array size is not a multiple of 3");
  require(faces.size() % 3 == 0, ErrorCode::kInvalidSize, "TriangleBvh: face array size is not a multiple of 3");
  const int nv = static_cast<int>(vertices.size() / 3);
  for (size_t i = 0; i < faces.size(); ++i) {
    if (faces[i] < 0 || faces[i] >= nv) {
      fail(ErrorCode::kInvalidArgument, "TriangleBvh: face " + std::to_string(i / 3) + " references vertex " +
                                            std::to_string(faces[i]) + " of " + std::to_string(nv));
    }
  }
  const int nf = num_faces();
  order_.resize(nf);
  std::vector<float> centroids(static_cast<size_t>(nf) * 3);
  for (int f = 0; f < nf; ++f) {
    order_[f] = f;
    for (int k = 0; k < 3; ++k) {
      centroids[f * 3 + k] =
          (verts_[faces_[f * 3] * 3 + k] + verts_[faces_[f * 3 + 1] * 3 + k] + verts_[faces_[f * 3 + 2] * 3 + k]) / 3.f;
    }
  }
  if (nf > 0) {
    nodes_.reserve(2 * static_cast<size_t>(nf / kLeafSize + 1));
    nodes_.emplace_back();
    build(0, 0, nf, centroids);
  }
}

// Fills node `self` for faces order_[begin, end); inner nodes allocate their two children as a pair.
void TriangleBvh::build(int self, int begin, int end, const std::vector<float>& centroids) {
  Node node{};
  float clo[3] = {3e38f, 3e38f, 3e38f}, chi[3] = {-3e38f, -3e38f, -3e38f};
  for (int k = 0; k < 3; ++k) node.lo[k] = 3e38f, node.hi[k] = -3e38f;
  for (int i = begin; i < end; ++i) {
    const int f = order_[i];
    for (int c = 0; c < 3; ++c) {
      const float* v = &verts_[faces_[f * 3 + c] * 3];
      for (int k = 0; k < 3; ++k) node.lo[k] = std::min(node.lo[k], v[k]), node.hi[k] = std::max(node.hi[k], v[k]);
    }
    for (int k = 0; k < 3; ++k) {
      clo[k] = std::min(clo[k], centroids[f * 3 + k]);
      chi[k] = std::max(chi[k], centroids[f * 3 + k]);
    }
  }
  if (end - begin <= kLeafSize) {
    node.first = begin;
    node.count = end - begin;
    nodes_[self] = node;
    return;
  }
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
  const int mid = (begin + end) / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) { return centroids[a * 3 + axis] < centroids[b * 3 + axis]; });
  const int left = static_cast<int>(nodes_.size());
  node.first = left;
  node.count = 0;
  nodes_[self] = node;
  nodes_.emplace_back();
  nodes_.emplace_back();
  build(left, begin, mid, centroids);
  build(left + 1, mid, end, centroids);
}

void TriangleBvh::test_face(const float* p, int f, MeshHit& best) const {
  const int* t = &faces_[f * 3];
  const TriangleHit h = closest_point_on_triangle(p, &verts_[t[0] * 3], &verts_[t[1] * 3], &verts_[t[2] * 3]);
  // Ties go to the lower face index so the answer does not depend on the visiting order.
  if (h.dist2 < best.dist2 || (h.dist2 == best.dist2 && f < best.face)) {
    best.face = f;
    best.dist2 = h.dist2;
    for (int k = 0; k < 3; ++k) best.bary[k] = h.bary[k];
  }
}

MeshHit TriangleBvh::closest(const float* p, int hint) const {
  MeshHit best;
  if (nodes_.empty()) return best;
  if (hint >= 0 && hint < num_faces()) test_face(p, hint, best);
  int stack[64];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[stack[--top]];
    if (box_dist2(p, n.lo, n.hi) > best.dist2) continue;
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) test_face(p, order_[i], best);
      continue;
    }
    const int l = n.first, r = n.first + 1;
    const float dl = box_dist2(p, nodes_[l].lo, nodes_[l].hi), dr = box_dist2(p, nodes_[r].lo, nodes_[r].hi);
    // Push the farther child first so the nearer one is visited first and tightens the bound.
    if (dl <= dr) {
      if (dr <= best.dist2) stack[top++] = r;
      if (dl <= best.dist2) stack[top++] = l;
    } else {
      if (dl <= best.dist2) stack[top++] = l;
      if (dr <= best.dist2) stack[top++] = r;
    }
  }
  return best;
}

MeshHit TriangleBvh::closest_brute_force(const float* p) const {
  MeshHit best;
  for (int f = 0; f < num_faces(); ++f) test_face(p, f, best);
  return best;
}

}  // namespace skirt::field
