// mesh_uv_charts.cpp: chart extraction (vertices split where a chart only touches itself at a corner),
// boundary loop, mean-value Tutte solve (Eigen SparseLU, deterministic), ARAP relaxation, box fitting;
// the packing itself is in mesh_uv_pack.cpp.
#include "body/mesh_uv_charts.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>
#include <tuple>

#include "base/error.hpp"
#include "body/mesh_uv_pack.hpp"

namespace skirt::body {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Chart {
  std::vector<int> faces;  // global face ids
  std::vector<int> local;  // 3 per face: local vertex of each corner
  std::vector<int> vert;   // local -> global vertex
  std::vector<int> loop;   // boundary loop, local ids, interior on the left
  std::vector<double> uv;  // 2 per local vertex
  double w = 0, h = 0;     // extent of uv (before packing)
};

int root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

double len3(const float* a, const float* b) {
  const double d0 = double(a[0]) - b[0], d1 = double(a[1]) - b[1], d2 = double(a[2]) - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

// Local vertices: corners (face, k) of the chart are merged across chart-interior edges, so a vertex
// where the chart meets itself only at a point gets one copy per fan.
void split_chart(const std::vector<int>& f, const std::vector<int>& face_chart, int c, Chart& ch,
                 const std::vector<std::tuple<int, int, int, int>>& edges) {
  std::vector<int> slot(face_chart.size(), -1);
  for (size_t i = 0; i < ch.faces.size(); ++i) slot[ch.faces[i]] = int(i);
  const int nc = int(ch.faces.size()) * 3;
  std::vector<int> parent(nc);
  std::iota(parent.begin(), parent.end(), 0);
  auto corner = [&](int face, int vtx) {
    const int s = slot[face];
    for (int k = 0; k < 3; ++k)
      if (f[3 * face + k] == vtx) return 3 * s + k;
    return -1;
  };
  // edges: (lo, hi, face a, face b) for every two-face edge.
  for (const auto& e : edges) {
    const int fa = std::get<2>(e), fb = std::get<3>(e);
    if (face_chart[fa] != c || face_chart[fb] != c) continue;
    for (int vtx : {std::get<0>(e), std::get<1>(e)}) {
      const int a = root(parent, corner(fa, vtx)), b = root(parent, corner(fb, vtx));
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }
  std::vector<int> id(nc, -1);
  ch.local.resize(nc);
  for (int q = 0; q < nc; ++q) {
    const int r = root(parent, q);
    if (id[r] < 0) {
      id[r] = int(ch.vert.size());
      ch.vert.push_back(f[3 * ch.faces[q / 3] + q % 3]);
    }
    ch.local[q] = id[r];
  }
}

// Boundary half-edges a->b (as in the faces) whose reverse is not in the chart; returns the number of
// loops and fills the first one.
int boundary_loops(Chart& ch, int* num_edges) {
  std::vector<std::pair<int, int>> he;
  for (size_t t = 0; t < ch.faces.size(); ++t)
    for (int k = 0; k < 3; ++k) he.emplace_back(ch.local[3 * t + k], ch.local[3 * t + (k + 1) % 3]);
  std::vector<std::pair<int, int>> sorted = he;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> next(ch.vert.size(), -1);
  int nb = 0, bad = 0;
  for (const auto& [a, b] : he)
    if (!std::binary_search(sorted.begin(), sorted.end(), std::make_pair(b, a))) {
      if (next[a] >= 0) ++bad;
      next[a] = b;
      ++nb;
    }
  *num_edges = int((he.size() + nb) / 2);
  if (bad) return -1;
  std::vector<char> seen(ch.vert.size(), 0);
  int loops = 0;
  for (size_t s = 0; s < ch.vert.size(); ++s) {
    if (next[s] < 0 || seen[s]) continue;
    ++loops;
    std::vector<int> l;
    for (int x = int(s); !seen[x]; x = next[x]) {
      if (x < 0) return -1;
      seen[x] = 1;
      l.push_back(x);
    }
    if (loops == 1) ch.loop = l;
  }
  return loops;
}

// Boundary angles on the chart's ellipse: four anchors nearest the corners of the unrolled chart's
// bounding box go to the diagonals, the vertices between them are spread by boundary arc length.
void place_boundary(const Chart& ch, const std::vector<double>& p, const std::vector<float>& v,
                    std::vector<double>& angle) {
  const int n = int(ch.loop.size());
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (int l : ch.loop)
    for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], p[2 * l + k]), hi[k] = std::max(hi[k], p[2 * l + k]);
  const double corners[4][2] = {{lo[0], lo[1]}, {hi[0], lo[1]}, {hi[0], hi[1]}, {lo[0], hi[1]}};
  int anchor[4];
  for (int c = 0; c < 4; ++c) {
    double best = 1e300;
    for (int i = 0; i < n; ++i) {
      const double dx = p[2 * ch.loop[i]] - corners[c][0], dy = p[2 * ch.loop[i] + 1] - corners[c][1];
      if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, anchor[c] = i;
    }
  }
  // Arc length along the loop from vertex 0.
  std::vector<double> s(n + 1, 0.0);
  for (int i = 0; i < n; ++i)
    s[i + 1] = s[i] + len3(&v[3 * ch.vert[ch.loop[i]]], &v[3 * ch.vert[ch.loop[(i + 1) % n]]]);
  // Anchors must be distinct and in loop order (cyclically) to be used; else one anchor, plain arc length.
  int order = 0;
  for (int c = 0; c < 4; ++c) order += (anchor[(c + 1) % 4] - anchor[c] + n) % n;
  const bool distinct =
      anchor[0] != anchor[1] && anchor[1] != anchor[2] && anchor[2] != anchor[3] && anchor[3] != anchor[0];
  const int nanchors = (distinct && order == n) ? 4 : 1;
  angle.assign(n, 0.0);
  for (int c = 0; c < nanchors; ++c) {
    const int i0 = anchor[c], i1 = nanchors == 4 ? anchor[(c + 1) % 4] : anchor[0];
    const double a0 = kPi * (1.25 + 0.5 * c), span = nanchors == 4 ? 0.5 * kPi : 2 * kPi;
    const int count = (i1 - i0 + n) % n == 0 ? n : (i1 - i0 + n) % n;
    auto arc = [&](int i) {  // arc length from i0 forward to i
      const double d = s[i] - s[i0];
      return d < 0 ? d + s[n] : d;
    };
    const double total = nanchors == 4 ? arc(i1) : s[n];
    for (int q = 0; q < count; ++q) {
      const int i = (i0 + q) % n;
      angle[i] = a0 + span * (total > 0 ? arc(i) / total : double(q) / count);
    }
  }
}

void embed_chart(Chart& ch, const std::vector<float>& v, const std::vector<int>& f, const ChartFrame& fr) {
  const int nv = int(ch.vert.size());
  // Unrolled coordinates around the frame's axis.
  double ax[3], r0[3], r1[3];
  for (int k = 0; k < 3; ++k) ax[k] = fr.axis[k], r0[k] = fr.ref[k];
  r1[0] = ax[1] * r0[2] - ax[2] * r0[1], r1[1] = ax[2] * r0[0] - ax[0] * r0[2], r1[2] = ax[0] * r0[1] - ax[1] * r0[0];
  std::vector<double> p(2 * nv), theta(nv), along(nv);
  double radius = 0;
  for (int i = 0; i < nv; ++i) {
    double q[3];
    for (int k = 0; k < 3; ++k) q[k] = double(v[3 * ch.vert[i] + k]) - fr.origin[k];
    const double t = q[0] * ax[0] + q[1] * ax[1] + q[2] * ax[2];
    const double c0 = q[0] * r0[0] + q[1] * r0[1] + q[2] * r0[2], c1 = q[0] * r1[0] + q[1] * r1[1] + q[2] * r1[2];
    theta[i] = std::atan2(c1, c0), along[i] = t;
    radius += std::sqrt(c0 * c0 + c1 * c1) / nv;
  }
  for (int i = 0; i < nv; ++i) p[2 * i] = radius * theta[i], p[2 * i + 1] = along[i];
  // Mirror the unrolled chart if its boundary runs clockwise there, so anchors keep the loop's order.
  double area2 = 0;
  const int n = int(ch.loop.size());
  for (int i = 0; i < n; ++i) {
    const int a = ch.loop[i], b = ch.loop[(i + 1) % n];
    area2 += p[2 * a] * p[2 * b + 1] - p[2 * b] * p[2 * a + 1];
  }
  if (area2 < 0)
    for (int i = 0; i < nv; ++i) p[2 * i] = -p[2 * i];
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], p[2 * i + k]), hi[k] = std::max(hi[k], p[2 * i + k]);
  // Ellipse with the unrolled aspect and the chart's surface area.
  double area3 = 0;
  for (int t : ch.faces) {
    const float *a = &v[3 * f[3 * t]], *b = &v[3 * f[3 * t + 1]], *c = &v[3 * f[3 * t + 2]];
    const double e1[3] = {double(b[0]) - a[0], double(b[1]) - a[1], double(b[2]) - a[2]};
    const double e2[3] = {double(c[0]) - a[0], double(c[1]) - a[1], double(c[2]) - a[2]};
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    area3 += 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
  }
  const double w0 = std::max(hi[0] - lo[0], 1e-9), h0 = std::max(hi[1] - lo[1], 1e-9);
  const double scale = std::sqrt(area3 / (kPi * 0.25 * w0 * h0));
  const double ea = 0.5 * w0 * scale, eb = 0.5 * h0 * scale;
  std::vector<double> angle;
  place_boundary(ch, p, v, angle);
  ch.uv.assign(2 * nv, 0.0);
  std::vector<int> bidx(nv, -1), unknown(nv, -1);
  for (int i = 0; i < n; ++i) {
    bidx[ch.loop[i]] = i;
    ch.uv[2 * ch.loop[i]] = ea * (1 + std::cos(angle[i]));
    ch.uv[2 * ch.loop[i] + 1] = eb * (1 + std::sin(angle[i]));
  }
  int nu = 0;
  for (int i = 0; i < nv; ++i)
    if (bidx[i] < 0) unknown[i] = nu++;
  ch.w = 2 * ea, ch.h = 2 * eb;
  if (nu == 0) return;
  // Mean-value weights: w_ij += tan(angle at i / 2) / |ij| for each face corner i.
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd rhs_u = Eigen::VectorXd::Zero(nu), rhs_v = Eigen::VectorXd::Zero(nu);
  for (size_t t = 0; t < ch.faces.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int i = ch.local[3 * t + k];
      if (unknown[i] < 0) continue;
      const float* pi = &v[3 * ch.vert[i]];
      for (int side = 1; side <= 2; ++side) {
        const int j = ch.local[3 * t + (k + side) % 3], o = ch.local[3 * t + (k + 3 - side) % 3];
        const float *pj = &v[3 * ch.vert[j]], *po = &v[3 * ch.vert[o]];
        double e1[3], e2[3];
        for (int q = 0; q < 3; ++q) e1[q] = double(pj[q]) - pi[q], e2[q] = double(po[q]) - pi[q];
        const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
        const double l2 = std::sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
        const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                              e1[0] * e2[1] - e1[1] * e2[0]};
        const double sn = std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
        const double cs = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
        const double wgt = sn / std::max(l1 * l2 + cs, 1e-30) / std::max(l1, 1e-12);
        trip.emplace_back(unknown[i], unknown[i], wgt);
        if (unknown[j] >= 0) {
          trip.emplace_back(unknown[i], unknown[j], -wgt);
        } else {
          rhs_u[unknown[i]] += wgt * ch.uv[2 * j];
          rhs_v[unknown[i]] += wgt * ch.uv[2 * j + 1];
        }
      }
    }
  Eigen::SparseMatrix<double> L(nu, nu);
  L.setFromTriplets(trip.begin(), trip.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
  lu.compute(L);
  if (lu.info() != Eigen::Success) fail(ErrorCode::kInternal, "build_uv_atlas: chart embedding system is singular");
  const Eigen::VectorXd su = lu.solve(rhs_u), sv = lu.solve(rhs_v);
  for (int i = 0; i < nv; ++i)
    if (unknown[i] >= 0) ch.uv[2 * i] = su[unknown[i]], ch.uv[2 * i + 1] = sv[unknown[i]];
}

// True if every chart triangle keeps a positive UV area and the boundary loop does not cross itself;
// for a disk that makes the map one-to-one.
bool injective(const Chart& ch, const std::vector<double>& uv) {
  for (size_t t = 0; t < ch.faces.size(); ++t) {
    const double* a = &uv[2 * ch.local[3 * t]];
    const double* b = &uv[2 * ch.local[3 * t + 1]];
    const double* c = &uv[2 * ch.local[3 * t + 2]];
    if (!((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0)) return false;
  }
  const int n = int(ch.loop.size());
  auto orient = [](const double* p, const double* q, const double* r) {
    return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]);
  };
  for (int i = 0; i < n; ++i)
    for (int j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours through the loop's end
      const double *p = &uv[2 * ch.loop[i]], *q = &uv[2 * ch.loop[(i + 1) % n]];
      const double *r = &uv[2 * ch.loop[j]], *s = &uv[2 * ch.loop[(j + 1) % n]];
      if (std::max(p[0], q[0]) < std::min(r[0], s[0]) || std::max(r[0], s[0]) < std::min(p[0], q[0]) ||
          std::max(p[1], q[1]) < std::min(r[1], s[1]) || std::max(r[1], s[1]) < std::min(p[1], q[1]))
        continue;
      const double d1 = orient(p, q, r), d2 = orient(p, q, s), d3 = orient(r, s, p), d4 = orient(r, s, q);
      if (((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0))) return false;
      if (d1 == 0 || d2 == 0 || d3 == 0 || d4 == 0) return false;  // touching counts as a failure
    }
  return true;
}

// As-rigid-as-possible relaxation with a free boundary (local/global iterations of Liu et al. 2008)
// from the Tutte embedding; the last injective iterate is kept, so a chart never ends up worse than
// bijective. It unrolls near-developable charts almost isometrically.
void arap_relax(Chart& ch, const std::vector<float>& v, int iterations) {
  const int nv = int(ch.vert.size()), nt = int(ch.faces.size());
  // Per triangle: flattened corners x (isometric), cotangent weight of the edge opposite each corner.
  std::vector<double> x(6 * nt), cot(3 * nt);
  for (int t = 0; t < nt; ++t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &v[3 * ch.vert[ch.local[3 * t + k]]];
    double e1[3], e2[3];
    for (int q = 0; q < 3; ++q) e1[q] = double(p[1][q]) - p[0][q], e2[q] = double(p[2][q]) - p[0][q];
    const double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    const double dx = (e2[0] * e1[0] + e2[1] * e1[1] + e2[2] * e1[2]) / l1;
    const double l2sq = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    const double dy = std::sqrt(std::max(l2sq - dx * dx, 0.0));
    const double c[3][2] = {{0, 0}, {l1, 0}, {dx, dy}};
    for (int k = 0; k < 3; ++k) x[6 * t + 2 * k] = c[k][0], x[6 * t + 2 * k + 1] = c[k][1];
    for (int k = 0; k < 3; ++k) {
      const double* o = c[k];
      const double* a = c[(k + 1) % 3];
      const double* b = c[(k + 2) % 3];
      const double ax = a[0] - o[0], ay = a[1] - o[1], bx = b[0] - o[0], by = b[1] - o[1];
      const double cross = std::fabs(ax * by - ay * bx);
      // Clamped so needle triangles cannot dominate (or make the system indefinite).
      cot[3 * t + k] = std::clamp((ax * bx + ay * by) / std::max(cross, 1e-20), -5.0, 5.0) * 0.5;
    }
  }
  // Cotangent Laplacian with local vertex 0 pinned (removes the translation null space).
  std::vector<Eigen::Triplet<double>> trip;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int i = ch.local[3 * t + (k + 1) % 3], j = ch.local[3 * t + (k + 2) % 3];
      const double w = cot[3 * t + k];
      for (const auto& [r, c, val] : {std::tuple<int, int, double>{i, i, w}, {j, j, w}, {i, j, -w}, {j, i, -w}})
        if (r != 0 && c != 0) trip.emplace_back(r - 1, c - 1, val);
    }
  if (nv < 3) return;
  Eigen::SparseMatrix<double> L(nv - 1, nv - 1);
  L.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(L);
  if (solver.info() != Eigen::Success) return;
  std::vector<double> uv = ch.uv;
  for (int it = 0; it < iterations; ++it) {
    Eigen::VectorXd bu = Eigen::VectorXd::Zero(nv - 1), bv = Eigen::VectorXd::Zero(nv - 1);
    for (int t = 0; t < nt; ++t) {
      // Best rotation mapping the flattened triangle onto its current UV image.
      Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const int ia = ch.local[3 * t + a], ib = ch.local[3 * t + b];
        const Eigen::Vector2d du(uv[2 * ia] - uv[2 * ib], uv[2 * ia + 1] - uv[2 * ib + 1]);
        const Eigen::Vector2d dx(x[6 * t + 2 * a] - x[6 * t + 2 * b], x[6 * t + 2 * a + 1] - x[6 * t + 2 * b + 1]);
        S += cot[3 * t + k] * du * dx.transpose();
      }
      Eigen::JacobiSVD<Eigen::Matrix2d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
      Eigen::Matrix2d U = svd.matrixU();
      Eigen::Matrix2d R = U * svd.matrixV().transpose();
      if (R.determinant() < 0) {
        U.col(1) *= -1;
        R = U * svd.matrixV().transpose();
      }
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        const int ia = ch.local[3 * t + a], ib = ch.local[3 * t + b];
        const Eigen::Vector2d dx(x[6 * t + 2 * a] - x[6 * t + 2 * b], x[6 * t + 2 * a + 1] - x[6 * t + 2 * b + 1]);
        const Eigen::Vector2d r = cot[3 * t + k] * (R * dx);
        if (ia != 0) bu[ia - 1] += r[0], bv[ia - 1] += r[1];
        if (ib != 0) bu[ib - 1] -= r[0], bv[ib - 1] -= r[1];
      }
    }
    // The pinned vertex stays where it is: move its column to the right-hand side.
    for (int t = 0; t < nt; ++t)
      for (int k = 0; k < 3; ++k) {
        const int i = ch.local[3 * t + (k + 1) % 3], j = ch.local[3 * t + (k + 2) % 3];
        if ((i == 0) == (j == 0)) continue;
        const int other = i == 0 ? j : i;
        bu[other - 1] += cot[3 * t + k] * uv[0], bv[other - 1] += cot[3 * t + k] * uv[1];
      }
    const Eigen::VectorXd su = solver.solve(bu), sv = solver.solve(bv);
    for (int i = 1; i < nv; ++i) uv[2 * i] = su[i - 1], uv[2 * i + 1] = sv[i - 1];
    if (injective(ch, uv)) ch.uv = uv;
  }
}

// Turns the chart to the angle (3 degree steps) of least bounding-box area, landscape, at the origin.
void fit_box(Chart& ch) {
  double best_area = 1e300, best_angle = 0;
  for (int step = 0; step < 30; ++step) {
    const double a = step * kPi / 60, c = std::cos(a), s = std::sin(a);
    double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
    for (int l : ch.loop) {
      const double u = c * ch.uv[2 * l] - s * ch.uv[2 * l + 1], w = s * ch.uv[2 * l] + c * ch.uv[2 * l + 1];
      lo[0] = std::min(lo[0], u), hi[0] = std::max(hi[0], u), lo[1] = std::min(lo[1], w), hi[1] = std::max(hi[1], w);
    }
    const double area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
    if (area < best_area * (1 - 1e-9)) best_area = area, best_angle = a;
  }
  const double c = std::cos(best_angle), s = std::sin(best_angle);
  for (size_t i = 0; i < ch.vert.size(); ++i) {
    const double u = ch.uv[2 * i], w = ch.uv[2 * i + 1];
    ch.uv[2 * i] = c * u - s * w, ch.uv[2 * i + 1] = s * u + c * w;
  }
  double lo[2] = {1e300, 1e300}, hi[2] = {-1e300, -1e300};
  for (size_t i = 0; i < ch.vert.size(); ++i)
    for (int k = 0; k < 2; ++k) lo[k] = std::min(lo[k], ch.uv[2 * i + k]), hi[k] = std::max(hi[k], ch.uv[2 * i + k]);
  for (size_t i = 0; i < ch.vert.size(); ++i)
    for (int k = 0; k < 2; ++k) ch.uv[2 * i + k] -= lo[k];
  ch.w = hi[0] - lo[0], ch.h = hi[1] - lo[1];
  if (ch.h > ch.w) {  // landscape: rotate by +90 degrees (keeps orientation)
    for (size_t i = 0; i < ch.vert.size(); ++i) {
      const double u = ch.uv[2 * i], w = ch.uv[2 * i + 1];
      ch.uv[2 * i] = ch.h - w, ch.uv[2 * i + 1] = u;
    }
    std::swap(ch.w, ch.h);
  }
}

}  // namespace

UvAtlas build_uv_atlas(const std::vector<float>& v, const std::vector<int>& f, const std::vector<int>& face_chart,
                       const std::vector<ChartFrame>& frames, float margin) {
  const int nf = int(f.size() / 3), nc = int(frames.size());
  require(int(face_chart.size()) == nf, ErrorCode::kInvalidSize, "build_uv_atlas: face_chart size differs from F");
  std::vector<Chart> charts(nc);
  for (int t = 0; t < nf; ++t) {
    require(face_chart[t] >= 0 && face_chart[t] < nc, ErrorCode::kInvalidArgument,
            "build_uv_atlas: face " + std::to_string(t) + " has chart label out of range");
    charts[face_chart[t]].faces.push_back(t);
  }
  // Two-face edges (lo, hi, face, face).
  std::vector<std::tuple<int, int, int>> he;
  for (int t = 0; t < nf; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = f[3 * t + k], b = f[3 * t + (k + 1) % 3];
      he.emplace_back(std::min(a, b), std::max(a, b), t);
    }
  std::sort(he.begin(), he.end());
  std::vector<std::tuple<int, int, int, int>> edges;
  for (size_t i = 0; i + 1 < he.size(); ++i)
    if (std::get<0>(he[i]) == std::get<0>(he[i + 1]) && std::get<1>(he[i]) == std::get<1>(he[i + 1]))
      edges.emplace_back(std::get<0>(he[i]), std::get<1>(he[i]), std::get<2>(he[i]), std::get<2>(he[i + 1]));
  for (int c = 0; c < nc; ++c) {
    Chart& ch = charts[c];
    if (ch.faces.empty()) continue;
    split_chart(f, face_chart, c, ch, edges);
    int ne = 0;
    const int loops = boundary_loops(ch, &ne);
    const int euler = int(ch.vert.size()) - ne + int(ch.faces.size());
    if (loops != 1 || euler != 1)
      fail(ErrorCode::kInternal, "build_uv_atlas: chart " + std::to_string(c) + " is not a disk (" +
                                     std::to_string(loops) + " boundary loops, Euler " + std::to_string(euler) + ")");
    embed_chart(ch, v, f, frames[c]);
    arap_relax(ch, v, 20);
    fit_box(ch);
  }
  std::vector<int> order;
  for (int c = 0; c < nc; ++c)
    if (!charts[c].faces.empty()) order.push_back(c);
  std::vector<std::pair<double, double>> boxes(nc, {0.0, 0.0});
  for (int c : order) boxes[c] = {charts[c].w, charts[c].h};
  std::vector<PackedBox> placed;
  const double scale = pack_boxes(boxes, margin, placed);
  UvAtlas atlas;
  atlas.num_charts = int(order.size());
  atlas.face_chart = face_chart;
  atlas.uv_faces.assign(3 * size_t(nf), 0);
  for (int c : order) {
    const Chart& ch = charts[c];
    const int base = int(atlas.uvs.size() / 2);
    for (size_t i = 0; i < ch.vert.size(); ++i) {
      // A turned chart is rotated by +90 degrees (orientation kept) within its box.
      const double u = placed[c].turned ? ch.h - ch.uv[2 * i + 1] : ch.uv[2 * i];
      const double w = placed[c].turned ? ch.uv[2 * i] : ch.uv[2 * i + 1];
      atlas.uvs.push_back(float(placed[c].x + scale * u));
      atlas.uvs.push_back(float(placed[c].y + scale * w));
    }
    for (size_t t = 0; t < ch.faces.size(); ++t)
      for (int k = 0; k < 3; ++k) atlas.uv_faces[3 * size_t(ch.faces[t]) + k] = base + ch.local[3 * t + k];
  }
  return atlas;
}

}  // namespace skirt::body
