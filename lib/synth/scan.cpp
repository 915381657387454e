// scan.cpp: scan sampling (area-uniform candidates, hidden-surface removal, exact-size subsampling)
// and the raw-scan holes (multi-view z-buffer visibility, random patches).
#include "synth/scan.hpp"

#include <algorithm>
#include <cmath>

#include "base/error.hpp"
#include "base/rng.hpp"
#include "body/mesh_normals.hpp"
#include "synth/collider.hpp"

namespace skirt::synth {

namespace {

constexpr float kPi = 3.14159265358979f;

struct Candidate {
  float p[3], n[3];
  int surface;  // 0 = body, 1 + i = garment i
};

// Area-weighted sampler over several meshes.
struct SurfaceSampler {
  struct Tri {
    int surface, face;
  };
  std::vector<Tri> tris;
  std::vector<double> cdf;
  std::vector<const std::vector<float>*> verts, normals;
  std::vector<const std::vector<int>*> faces;

  void add(int surface, const std::vector<float>& v, const std::vector<float>& n, const std::vector<int>& f) {
    verts.resize(std::max<size_t>(verts.size(), surface + 1));
    normals.resize(verts.size());
    faces.resize(verts.size());
    verts[surface] = &v, normals[surface] = &n, faces[surface] = &f;
    double acc = cdf.empty() ? 0.0 : cdf.back();
    for (size_t t = 0; t * 3 < f.size(); ++t) {
      const float* a = &v[f[t * 3] * 3];
      const float* b = &v[f[t * 3 + 1] * 3];
      const float* c = &v[f[t * 3 + 2] * 3];
      const double ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
      const double vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
      const double cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
      acc += 0.5 * std::sqrt(cx * cx + cy * cy + cz * cz);
      tris.push_back({surface, static_cast<int>(t)});
      cdf.push_back(acc);
    }
  }

  Candidate sample(Rng& rng) const {
    const double r =
        (rng.next() * (1.0 / 4294967296.0) + rng.next() * (1.0 / 4294967296.0 / 4294967296.0)) * cdf.back();
    const size_t i =
        std::min(cdf.size() - 1, static_cast<size_t>(std::upper_bound(cdf.begin(), cdf.end(), r) - cdf.begin()));
    const Tri& t = tris[i];
    const std::vector<float>& v = *verts[t.surface];
    const std::vector<float>& n = *normals[t.surface];
    const int* f = &(*faces[t.surface])[t.face * 3];
    // Uniform barycentrics: (1 - √u, √u (1 - w), √u w).
    const float su = std::sqrt(rng.uniform()), w = rng.uniform();
    const float b[3] = {1.f - su, su * (1.f - w), su * w};
    Candidate c;
    c.surface = t.surface;
    float nl = 0.f;
    for (int k = 0; k < 3; ++k) {
      c.p[k] = b[0] * v[f[0] * 3 + k] + b[1] * v[f[1] * 3 + k] + b[2] * v[f[2] * 3 + k];
      c.n[k] = b[0] * n[f[0] * 3 + k] + b[1] * n[f[1] * 3 + k] + b[2] * n[f[2] * 3 + k];
      nl += c.n[k] * c.n[k];
    }
    nl = std::sqrt(nl);
    if (nl < 1e-12f) {
      // Degenerate normals: fall back to the face normal.
      const float* a = &v[f[0] * 3];
      const float* bb = &v[f[1] * 3];
      const float* cc = &v[f[2] * 3];
      const float u[3] = {bb[0] - a[0], bb[1] - a[1], bb[2] - a[2]}, q[3] = {cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]};
      c.n[0] = u[1] * q[2] - u[2] * q[1], c.n[1] = u[2] * q[0] - u[0] * q[2], c.n[2] = u[0] * q[1] - u[1] * q[0];
      nl = std::sqrt(c.n[0] * c.n[0] + c.n[1] * c.n[1] + c.n[2] * c.n[2]) + 1e-30f;
    }
    for (int k = 0; k < 3; ++k) c.n[k] /= nl;
    return c;
  }
};

// A perspective camera looking at `target` from `eye`, with a square image of `res` pixels.
struct Camera {
  float eye[3], right[3], up[3], fwd[3];
  float focal;  // pixels
  int res;

  bool project(const float* p, float& px, float& py, float& depth) const {
    const float d[3] = {p[0] - eye[0], p[1] - eye[1], p[2] - eye[2]};
    depth = d[0] * fwd[0] + d[1] * fwd[1] + d[2] * fwd[2];
    if (depth < 1e-3f) return false;
    px = 0.5f * res + focal * (d[0] * right[0] + d[1] * right[1] + d[2] * right[2]) / depth;
    py = 0.5f * res - focal * (d[0] * up[0] + d[1] * up[1] + d[2] * up[2]) / depth;
    return true;
  }
};

Camera look_at(const float eye[3], const float target[3], float fov_deg, int res) {
  Camera c;
  for (int k = 0; k < 3; ++k) c.eye[k] = eye[k], c.fwd[k] = target[k] - eye[k];
  float l = std::sqrt(c.fwd[0] * c.fwd[0] + c.fwd[1] * c.fwd[1] + c.fwd[2] * c.fwd[2]);
  for (float& x : c.fwd) x /= l;
  // right = fwd × y_up, up = right × fwd.
  c.right[0] = -c.fwd[2], c.right[1] = 0.f, c.right[2] = c.fwd[0];
  l = std::sqrt(c.right[0] * c.right[0] + c.right[2] * c.right[2]);
  for (float& x : c.right) x /= l;
  c.up[0] = c.right[1] * c.fwd[2] - c.right[2] * c.fwd[1];
  c.up[1] = c.right[2] * c.fwd[0] - c.right[0] * c.fwd[2];
  c.up[2] = c.right[0] * c.fwd[1] - c.right[1] * c.fwd[0];
  c.res = res;
  c.focal = 0.5f * res / std::tan(0.5f * fov_deg * kPi / 180.f);
  return c;
}

// Rasterises every triangle of every mesh into a depth buffer (nearest depth per pixel).
void rasterize(const Camera& cam, const std::vector<ScanMesh>& meshes, std::vector<float>& zbuf) {
  const int R = cam.res;
  zbuf.assign(static_cast<size_t>(R) * R, 1e30f);
  for (const ScanMesh& m : meshes) {
    const std::vector<float>& v = *m.vertices;
    const std::vector<int>& f = *m.faces;
    const size_t V = v.size() / 3;
    std::vector<float> sx(V), sy(V), sz(V);
    std::vector<char> ok(V);
    for (size_t i = 0; i < V; ++i) ok[i] = cam.project(&v[i * 3], sx[i], sy[i], sz[i]);
    for (size_t t = 0; t + 2 < f.size(); t += 3) {
      const int a = f[t], b = f[t + 1], c = f[t + 2];
      if (!ok[a] || !ok[b] || !ok[c]) continue;
      const float x0 = std::min({sx[a], sx[b], sx[c]}), x1 = std::max({sx[a], sx[b], sx[c]});
      const float y0 = std::min({sy[a], sy[b], sy[c]}), y1 = std::max({sy[a], sy[b], sy[c]});
      const int ix0 = std::max(0, static_cast<int>(std::floor(x0))), ix1 = std::min(R - 1, static_cast<int>(x1));
      const int iy0 = std::max(0, static_cast<int>(std::floor(y0))), iy1 = std::min(R - 1, static_cast<int>(y1));
      if (ix0 > ix1 || iy0 > iy1) continue;
      const float area = (sx[b] - sx[a]) * (sy[c] - sy[a]) - (sx[c] - sx[a]) * (sy[b] - sy[a]);
      if (std::abs(area) < 1e-12f) continue;
      const float inv = 1.f / area;
      for (int y = iy0; y <= iy1; ++y)
        for (int x = ix0; x <= ix1; ++x) {
          const float px = x + 0.5f, py = y + 0.5f;
          const float w0 = ((sx[b] - px) * (sy[c] - py) - (sx[c] - px) * (sy[b] - py)) * inv;
          const float w1 = ((sx[c] - px) * (sy[a] - py) - (sx[a] - px) * (sy[c] - py)) * inv;
          const float w2 = 1.f - w0 - w1;
          if (w0 < 0.f || w1 < 0.f || w2 < 0.f) continue;
          const float z = w0 * sz[a] + w1 * sz[b] + w2 * sz[c];
          float& d = zbuf[static_cast<size_t>(y) * R + x];
          d = std::min(d, z);
        }
    }
  }
}

}  // namespace

VerticalParity::VerticalParity(const std::vector<float>& points, const std::vector<int>& tris, float cell)
    : p_(points), t_(tris), cell_(cell) {
  float hi[2] = {-1e30f, -1e30f};
  lo_[0] = lo_[1] = 1e30f;
  for (size_t i = 0; i < p_.size(); i += 3) {
    lo_[0] = std::min(lo_[0], p_[i]), hi[0] = std::max(hi[0], p_[i]);
    lo_[1] = std::min(lo_[1], p_[i + 2]), hi[1] = std::max(hi[1], p_[i + 2]);
  }
  if (p_.empty()) lo_[0] = lo_[1] = hi[0] = hi[1] = 0.f;
  nx_ = std::max(1, static_cast<int>(std::ceil((hi[0] - lo_[0]) / cell_)) + 1);
  nz_ = std::max(1, static_cast<int>(std::ceil((hi[1] - lo_[1]) / cell_)) + 1);
  start_.assign(static_cast<size_t>(nx_) * nz_ + 1, 0);
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (size_t c = 0; c + 1 < start_.size(); ++c) start_[c + 1] += start_[c];
      items_.assign(start_.back(), 0);
      fill.assign(start_.begin(), start_.end() - 1);
    }
    for (size_t t = 0; t + 2 < t_.size(); t += 3) {
      float x0 = 1e30f, x1 = -1e30f, z0 = 1e30f, z1 = -1e30f;
      for (int k = 0; k < 3; ++k) {
        const float* q = &p_[t_[t + k] * 3];
        x0 = std::min(x0, q[0]), x1 = std::max(x1, q[0]), z0 = std::min(z0, q[2]), z1 = std::max(z1, q[2]);
      }
      const int i0 = static_cast<int>((x0 - lo_[0]) / cell_), i1 = static_cast<int>((x1 - lo_[0]) / cell_);
      const int k0 = static_cast<int>((z0 - lo_[1]) / cell_), k1 = static_cast<int>((z1 - lo_[1]) / cell_);
      for (int k = k0; k <= k1; ++k)
        for (int i = i0; i <= i1; ++i) {
          const size_t c = static_cast<size_t>(k) * nx_ + i;
          if (pass == 0)
            ++start_[c + 1];
          else
            items_[fill[c]++] = static_cast<int>(t / 3);
        }
    }
  }
}

bool VerticalParity::inside(const float* p) const {
  const float u = (p[0] - lo_[0]) / cell_, w = (p[2] - lo_[1]) / cell_;
  if (!(u >= 0.f) || !(w >= 0.f) || u >= nx_ || w >= nz_) return false;
  const size_t c = static_cast<size_t>(w) * nx_ + static_cast<size_t>(u);
  int above = 0, below = 0;
  for (uint32_t i = start_[c]; i < start_[c + 1]; ++i) {
    const int* t = &t_[items_[i] * 3];
    const float* a = &p_[t[0] * 3];
    const float* b = &p_[t[1] * 3];
    const float* d = &p_[t[2] * 3];
    // 2-D barycentrics of (x, z) in the projected triangle; half-open rule on shared edges.
    const float area = (b[0] - a[0]) * (d[2] - a[2]) - (d[0] - a[0]) * (b[2] - a[2]);
    if (std::abs(area) < 1e-14f) continue;
    const float l1 = ((p[0] - a[0]) * (d[2] - a[2]) - (d[0] - a[0]) * (p[2] - a[2])) / area;
    const float l2 = ((b[0] - a[0]) * (p[2] - a[2]) - (p[0] - a[0]) * (b[2] - a[2])) / area;
    const float l0 = 1.f - l1 - l2;
    if (l0 < 0.f || l1 < 0.f || l2 <= 0.f || l0 >= 1.f) continue;
    const float y = l0 * a[1] + l1 * b[1] + l2 * d[1];
    if (y > p[1])
      ++above;
    else
      ++below;
  }
  return (above & 1) || (below & 1);
}

ScanCloud sample_scan(const ScanMesh& body, const std::vector<Garment>& garments,
                      const std::vector<std::vector<float>>& garment_vertices, const ScanOptions& o, uint64_t seed) {
  require(o.points > 0 && o.views > 0 && o.resolution >= 16 && o.patches >= 0 && o.patch_radius >= 0.f,
          ErrorCode::kInvalidArgument, "ScanOptions: points, views, resolution must be positive");
  require(body.vertices && body.faces && garments.size() == garment_vertices.size(), ErrorCode::kInvalidArgument,
          "sample_scan: body mesh missing or garment positions do not match the garments");
  const int G = static_cast<int>(garments.size());
  std::vector<std::vector<float>> normals(G + 1);
  body::compute_vertex_normals(*body.vertices, *body.faces, normals[0]);
  for (int g = 0; g < G; ++g) body::compute_vertex_normals(garment_vertices[g], garments[g].faces, normals[g + 1]);
  SurfaceSampler sampler;
  sampler.add(0, *body.vertices, normals[0], *body.faces);
  for (int g = 0; g < G; ++g) sampler.add(g + 1, garment_vertices[g], normals[g + 1], garments[g].faces);
  // What each garment encloses, and the body's signed distance for garment samples.
  std::vector<VerticalParity> enclosed;
  for (int g = 0; g < G; ++g) {
    std::vector<float> pts;
    std::vector<int> tris;
    closed_surface(garments[g], garment_vertices[g], pts, tris);
    enclosed.emplace_back(pts, tris);
  }
  MeshCollider body_sdf(0.01f);
  body_sdf.set_frame(*body.vertices, *body.vertices, *body.faces);
  auto visible = [&](const Candidate& c) {
    // Hidden by every garment layer outside this surface (the body is under all of them).
    for (int g = c.surface; g < G; ++g)
      if (enclosed[g].inside(c.p)) return false;
    if (c.surface > 0) {
      const ColliderHit h = body_sdf.query(c.p, 1.f);
      if (h.found && h.dist < -0.002f) return false;  // cloth poking into the body
    }
    return true;
  };
  Rng rng(seed * 0x9E3779B97F4A7C15ULL + 1);
  std::vector<Candidate> kept;
  int batch = o.points * 2;
  for (int round = 0; round < 8 && static_cast<int>(kept.size()) < o.points; ++round) {
    std::vector<Candidate> cand(batch);
    for (auto& c : cand) c = sampler.sample(rng);
    std::vector<char> vis(batch);
#pragma omp parallel for schedule(static)
    for (int i = 0; i < batch; ++i) vis[i] = visible(cand[i]);
    for (int i = 0; i < batch; ++i)
      if (vis[i]) kept.push_back(cand[i]);
    batch *= 2;
  }
  require(static_cast<int>(kept.size()) >= o.points, ErrorCode::kInvalidValue,
          "sample_scan: the visible surface is too small to sample " + std::to_string(o.points) + " points");
  // Exactly `points` of the kept candidates, uniformly (partial Fisher-Yates), in sample order.
  for (int i = 0; i < o.points; ++i) std::swap(kept[i], kept[i + rng.below(static_cast<uint32_t>(kept.size() - i))]);
  kept.resize(o.points);

  std::vector<char> keep(kept.size(), 1);
  ScanCloud out;
  if (o.raw) {
    // Cameras on two rings around the subject, looking at its centre.
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (const Candidate& c : kept)
      for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], c.p[k]), hi[k] = std::max(hi[k], c.p[k]);
    const float centre[3] = {0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2])};
    const float height = hi[1] - lo[1];
    std::vector<ScanMesh> meshes{body};
    for (int g = 0; g < G; ++g) meshes.push_back({&garment_vertices[g], &garments[g].faces});
    std::vector<char> seen(kept.size(), 0);
    const float yaw0 = rng.uniform() * 2.f * kPi;
    for (int view = 0; view < o.views; ++view) {
      const int ring = view % 2;
      const float yaw = yaw0 + 2.f * kPi * view / o.views;
      const float dist = 2.2f + 0.5f * height;
      const float eye[3] = {centre[0] + dist * std::sin(yaw), lo[1] + (ring == 0 ? 0.35f : 1.05f) * height,
                            centre[2] + dist * std::cos(yaw)};
      const Camera cam = look_at(eye, centre, 50.f, o.resolution);
      std::vector<float> zbuf;
      rasterize(cam, meshes, zbuf);
#pragma omp parallel for schedule(static)
      for (int i = 0; i < static_cast<int>(kept.size()); ++i) {
        if (seen[i]) continue;
        const Candidate& c = kept[i];
        float px, py, depth;
        if (!cam.project(c.p, px, py, depth)) continue;
        const float to[3] = {cam.eye[0] - c.p[0], cam.eye[1] - c.p[1], cam.eye[2] - c.p[2]};
        const float facing = (to[0] * c.n[0] + to[1] * c.n[1] + to[2] * c.n[2]) /
                             std::sqrt(to[0] * to[0] + to[1] * to[1] + to[2] * to[2]);
        if (facing < 0.1f) continue;  // grazing or back-facing: a scanner gets nothing there
        const int x = static_cast<int>(px), y = static_cast<int>(py);
        if (x < 0 || y < 0 || x >= o.resolution || y >= o.resolution) continue;
        float z = 1e30f;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = std::clamp(x + dx, 0, o.resolution - 1), yy = std::clamp(y + dy, 0, o.resolution - 1);
            z = std::min(z, zbuf[static_cast<size_t>(yy) * o.resolution + xx]);
          }
        if (depth <= z + o.depth_tolerance) seen[i] = 1;
      }
    }
    for (size_t i = 0; i < kept.size(); ++i)
      if (!seen[i]) keep[i] = 0, ++out.hidden_unseen;
    // Missing patches around random surviving points.
    for (int h = 0; h < o.patches; ++h) {
      const Candidate& centre_pt = kept[rng.below(static_cast<uint32_t>(kept.size()))];
      const float r = o.patch_radius * (0.5f + rng.uniform());
      for (size_t i = 0; i < kept.size(); ++i) {
        if (!keep[i]) continue;
        float d2 = 0;
        for (int k = 0; k < 3; ++k) d2 += (kept[i].p[k] - centre_pt.p[k]) * (kept[i].p[k] - centre_pt.p[k]);
        if (d2 < r * r) keep[i] = 0, ++out.hidden_patches;
      }
    }
  }
  for (size_t i = 0; i < kept.size(); ++i) {
    if (!keep[i]) continue;
    out.points.insert(out.points.end(), kept[i].p, kept[i].p + 3);
    out.normals.insert(out.normals.end(), kept[i].n, kept[i].n + 3);
  }
  return out;
}

}  // namespace skirt::synth
