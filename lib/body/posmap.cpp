// posmap.cpp: UV-space rasterisation (CPU reference and device), the query set and barycentric
// interpolation of per-vertex attributes (posmaps, query positions/normals/weights).
#include "body/posmap.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <string>

#include "base/error.hpp"
#include "runtime/launch.hpp"
#include "runtime/runtime.hpp"

namespace skirt::body {

namespace {

constexpr int kSub = 256;  // fixed-point subpixel steps per pixel (8 bits)

void check_atlas(const BodyModel& m, const char* who) {
  const int F = m.num_faces();
  const size_t T = m.uvs.size() / 2;
  require(m.uvs.size() % 2 == 0 && T > 0, ErrorCode::kInvalidSize,
          std::string(who) + ": model '" + m.name + "' has no UV atlas (uvs empty)");
  require(m.uv_faces.size() == static_cast<size_t>(F) * 3, ErrorCode::kInvalidSize,
          std::string(who) + ": model '" + m.name + "': uv_faces has " + std::to_string(m.uv_faces.size()) +
              " indices, expected 3 per face (" + std::to_string(F * 3) + ")");
  // (if + fail, not require: the message must not be built for every index)
  for (size_t i = 0; i < m.uv_faces.size(); ++i)
    if (m.uv_faces[i] < 0 || static_cast<size_t>(m.uv_faces[i]) >= T)
      fail(ErrorCode::kInvalidValue, std::string(who) + ": model '" + m.name + "': uv_faces[" + std::to_string(i) +
                                         "] = " + std::to_string(m.uv_faces[i]) + " is outside [0, " +
                                         std::to_string(T) + ")");
}

int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

int64_t edge(int64_t ax, int64_t ay, int64_t bx, int64_t by, int64_t px, int64_t py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

}  // namespace

int UvRaster::covered() const {
  int n = 0;
  for (int f : face) n += f >= 0;
  return n;
}

std::vector<int> uv_fixed_point(const BodyModel& m, int R) {
  require(R >= 1 && R <= 4096, ErrorCode::kInvalidArgument,
          "uv raster: resolution " + std::to_string(R) + " outside [1, 4096]");
  std::vector<int> out(m.uvs.size());
  for (size_t t = 0; t + 1 < m.uvs.size(); t += 2) {
    const double u = m.uvs[t], v = m.uvs[t + 1];
    if (!(std::isfinite(u) && std::isfinite(v) && std::fabs(u) < 16 && std::fabs(v) < 16))
      fail(ErrorCode::kInvalidValue,
           "uv raster: model '" + m.name + "': uv " + std::to_string(t / 2) + " is not finite or far outside [0,1]");
    out[t] = static_cast<int>(std::lround(u * R * kSub));
    out[t + 1] = static_cast<int>(std::lround((1.0 - v) * R * kSub));
  }
  return out;
}

UvRaster rasterize_uv_cpu(const BodyModel& m, int R) {
  check_atlas(m, "rasterize_uv_cpu");
  const std::vector<int> fx = uv_fixed_point(m, R);
  UvRaster out;
  out.resolution = R;
  out.face.assign(static_cast<size_t>(R) * R, -1);
  out.bary.assign(static_cast<size_t>(R) * R * 3, 0.f);
  // Faces in increasing order with a strict "not yet covered" test: the lowest face id wins ties.
  for (int f = 0; f < m.num_faces(); ++f) {
    const int* t = &m.uv_faces[f * 3];
    const int64_t ax = fx[t[0] * 2], ay = fx[t[0] * 2 + 1], bx = fx[t[1] * 2], by = fx[t[1] * 2 + 1];
    const int64_t cx = fx[t[2] * 2], cy = fx[t[2] * 2 + 1];
    int64_t area = edge(ax, ay, bx, by, cx, cy);
    if (area == 0) continue;
    const int64_t sgn = area > 0 ? 1 : -1;
    area *= sgn;
    const int64_t c0 = std::max<int64_t>(0, -floor_div(-(std::min({ax, bx, cx}) - kSub / 2), kSub));
    const int64_t c1 = std::min<int64_t>(R - 1, floor_div(std::max({ax, bx, cx}) - kSub / 2, kSub));
    const int64_t r0 = std::max<int64_t>(0, -floor_div(-(std::min({ay, by, cy}) - kSub / 2), kSub));
    const int64_t r1 = std::min<int64_t>(R - 1, floor_div(std::max({ay, by, cy}) - kSub / 2, kSub));
    for (int64_t r = r0; r <= r1; ++r) {
      for (int64_t c = c0; c <= c1; ++c) {
        const int64_t px = c * kSub + kSub / 2, py = r * kSub + kSub / 2;
        const int64_t w0 = sgn * edge(bx, by, cx, cy, px, py);
        const int64_t w1 = sgn * edge(cx, cy, ax, ay, px, py);
        const int64_t w2 = sgn * edge(ax, ay, bx, by, px, py);
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const size_t p = static_cast<size_t>(r) * R + c;
        if (out.face[p] >= 0) continue;
        out.face[p] = f;
        const float fa = static_cast<float>(area);
        out.bary[p * 3 + 0] = static_cast<float>(w0) / fa;
        out.bary[p * 3 + 1] = static_cast<float>(w1) / fa;
        out.bary[p * 3 + 2] = static_cast<float>(w2) / fa;
      }
    }
  }
  return out;
}

UvRaster rasterize_uv_device(Runtime& rt, const BodyModel& m, int R) {
  check_atlas(m, "rasterize_uv_device");
  const std::vector<int> fx = uv_fixed_point(m, R);
  const int F = m.num_faces();
  const size_t npix = static_cast<size_t>(R) * R;
  Buffer uv(rt, fx.size() * sizeof(int)), tri(rt, m.uv_faces.size() * sizeof(int) + 4);
  uv.write(rt, fx.data(), fx.size() * sizeof(int));
  if (F > 0) tri.write(rt, m.uv_faces.data(), m.uv_faces.size() * sizeof(int));
  Buffer face(rt, npix * sizeof(int)), bary(rt, npix * 3 * sizeof(float));
  const std::vector<int> init(npix, INT_MAX);
  face.write(rt, init.data(), npix * sizeof(int));
  if (F > 0) {
    cl_kernel k = rt.kernel("body_posmap", "skirt_body_posmap_raster");
    set_args(k, cl_int(F), cl_int(R), uv, tri, face);
    launch1d(rt, k, static_cast<size_t>(F), 64);
  }
  cl_kernel kb = rt.kernel("body_posmap", "skirt_body_posmap_bary");
  set_args(kb, cl_int(R), uv, tri, face, bary);
  launch1d(rt, kb, npix, 64);
  UvRaster out;
  out.resolution = R;
  out.face.resize(npix);
  out.bary.resize(npix * 3);
  face.read(rt, out.face.data(), npix * sizeof(int));
  bary.read(rt, out.bary.data(), npix * 3 * sizeof(float));
  return out;
}

float snap_query_uv(float x) {
  // (pix_coord_convert(x, resl=256) * 255).round() / 255, in fp32 as torch; nearbyint = half-to-even.
  const float corner = (x - 1.f / 512.f) * 256.f / 255.f;
  return std::nearbyint(corner * 255.f) / 255.f;
}

QuerySet make_query_set(const UvRaster& r) {
  QuerySet q;
  q.resolution = r.resolution;
  const int R = r.resolution;
  for (int p = 0; p < R * R; ++p) {
    if (r.face[p] < 0) continue;
    q.pixel.push_back(p);
    q.face.push_back(r.face[p]);
    for (int k = 0; k < 3; ++k) q.bary.push_back(r.bary[p * 3 + k]);
    // Exact pixel centre in image space (x = column, y = row), then SkiRT's snapping.
    const float cx = (static_cast<float>(p % R) + 0.5f) / static_cast<float>(R);
    const float cy = (static_cast<float>(p / R) + 0.5f) / static_cast<float>(R);
    const float sx = snap_query_uv(cx), sy = snap_query_uv(cy);
    q.uv.push_back(sx);
    q.uv.push_back(sy);
    q.uv_grid.push_back(2.f * sx - 1.f);
    q.uv_grid.push_back(2.f * sy - 1.f);
  }
  return q;
}

QuerySet make_query_set_at(const BodyModel& m, const std::vector<int>& face, const std::vector<float>& bary) {
  const size_t N = face.size();
  require(bary.size() == 3 * N, ErrorCode::kInvalidSize, "make_query_set_at: bary must hold 3 floats per point");
  require(m.uv_faces.size() == m.faces.size() && !m.uvs.empty(), ErrorCode::kInvalidSize,
          "make_query_set_at: the body has no UV atlas");
  const int F = m.num_faces(), T = static_cast<int>(m.uvs.size() / 2);
  QuerySet q;
  q.face = face;
  q.bary = bary;
  q.pixel.assign(N, -1);
  for (size_t i = 0; i < N; ++i) {
    require(face[i] >= 0 && face[i] < F, ErrorCode::kInvalidValue,
            "make_query_set_at: face index " + std::to_string(face[i]) + " out of range");
    float u = 0, v = 0;
    for (int k = 0; k < 3; ++k) {
      const int t = m.uv_faces[3 * static_cast<size_t>(face[i]) + k];
      require(t >= 0 && t < T, ErrorCode::kInvalidValue, "make_query_set_at: UV index out of range");
      u += bary[3 * i + k] * m.uvs[2 * static_cast<size_t>(t)];
      v += bary[3 * i + k] * m.uvs[2 * static_cast<size_t>(t) + 1];
    }
    // Image space (x = u, y = 1 - v, as uv_fixed_point), then snap_query_uv's affine map unrounded.
    const float sx = std::clamp((u - 1.f / 512.f) * 256.f / 255.f, 0.f, 1.f);
    const float sy = std::clamp((1.f - v - 1.f / 512.f) * 256.f / 255.f, 0.f, 1.f);
    q.uv.push_back(sx);
    q.uv.push_back(sy);
    q.uv_grid.push_back(2.f * sx - 1.f);
    q.uv_grid.push_back(2.f * sy - 1.f);
  }
  return q;
}

std::vector<float> interpolate_cpu(const std::vector<int>& faces, const float* attr, int V, int C, int frames,
                                   const std::vector<int>& pf, const std::vector<float>& pb, bool normalize) {
  const size_t N = pf.size();
  require(pb.size() == N * 3, ErrorCode::kInvalidSize, "interpolate_cpu: bary must hold 3 floats per point");
  std::vector<float> out(static_cast<size_t>(frames) * N * C, 0.f);
  for (int f = 0; f < frames; ++f) {
    const float* a = attr + static_cast<size_t>(f) * V * C;
    for (size_t n = 0; n < N; ++n) {
      const int face = pf[n];
      if (face < 0) continue;
      float* o = &out[(static_cast<size_t>(f) * N + n) * C];
      for (int k = 0; k < 3; ++k) {
        const float b = pb[n * 3 + k];
        const float* src = a + static_cast<size_t>(faces[face * 3 + k]) * C;
        for (int c = 0; c < C; ++c) o[c] += b * src[c];
      }
      if (normalize) {
        double len = 0;
        for (int c = 0; c < C; ++c) len += static_cast<double>(o[c]) * o[c];
        len = std::sqrt(len);
        if (len > 0)
          for (int c = 0; c < C; ++c) o[c] = static_cast<float>(o[c] / len);
      }
    }
  }
  return out;
}

std::vector<float> posmap_cpu(const BodyModel& m, const UvRaster& r, const float* vertices) {
  return interpolate_cpu(m.faces, vertices, m.num_vertices, 3, 1, r.face, r.bary, false);
}

BaryInterpolator::BaryInterpolator(Runtime& rt, const BodyModel& m, const std::vector<int>& pf,
                                   const std::vector<float>& pb)
    : rt_(rt), num_vertices_(m.num_vertices), num_points_(static_cast<int>(pf.size())) {
  require(pb.size() == pf.size() * 3, ErrorCode::kInvalidSize, "BaryInterpolator: bary must hold 3 floats per point");
  for (size_t i = 0; i < pf.size(); ++i)
    if (pf[i] >= m.num_faces())
      fail(ErrorCode::kInvalidValue, "BaryInterpolator: point " + std::to_string(i) + " has face " +
                                         std::to_string(pf[i]) + " but the model '" + m.name + "' has " +
                                         std::to_string(m.num_faces()) + " faces");
  faces_ = Buffer(rt, m.faces.size() * sizeof(int) + 4);
  if (!m.faces.empty()) faces_.write(rt, m.faces.data(), m.faces.size() * sizeof(int));
  point_face_ = Buffer(rt, pf.size() * sizeof(int) + 4);
  point_bary_ = Buffer(rt, pb.size() * sizeof(float) + 4);
  if (!pf.empty()) {
    point_face_.write(rt, pf.data(), pf.size() * sizeof(int));
    point_bary_.write(rt, pb.data(), pb.size() * sizeof(float));
  }
}

BaryInterpolator BaryInterpolator::for_posmap(Runtime& rt, const BodyModel& m, const UvRaster& r) {
  return BaryInterpolator(rt, m, r.face, r.bary);
}

BaryInterpolator BaryInterpolator::for_queries(Runtime& rt, const BodyModel& m, const QuerySet& q) {
  return BaryInterpolator(rt, m, q.face, q.bary);
}

void BaryInterpolator::interpolate(const Buffer& attr, int C, int frames, size_t attr_frame_stride, Buffer& out,
                                   bool normalize, size_t out_frame_stride, size_t point_stride,
                                   size_t channel_stride) {
  require(C > 0 && frames >= 0, ErrorCode::kInvalidArgument, "BaryInterpolator: channels must be > 0");
  const size_t N = static_cast<size_t>(num_points_);
  if (point_stride == 0) point_stride = static_cast<size_t>(C);
  if (out_frame_stride == 0) out_frame_stride = N * C;
  const size_t need_attr = ((frames > 0 ? frames - 1 : 0) * attr_frame_stride + static_cast<size_t>(num_vertices_) * C);
  require(attr.bytes() >= need_attr * sizeof(float), ErrorCode::kInvalidSize,
          "BaryInterpolator: attribute buffer holds " + std::to_string(attr.floats()) + " floats, needs " +
              std::to_string(need_attr));
  const size_t last = N == 0 ? 0 : (N - 1) * point_stride + (C - 1) * channel_stride + 1;
  const size_t need_out = frames == 0 ? 0 : (frames - 1) * out_frame_stride + last;
  if (!out || out.bytes() < need_out * sizeof(float)) out = Buffer(rt_, std::max<size_t>(need_out, 1) * sizeof(float));
  if (N == 0 || frames == 0) return;
  require(need_out < (size_t(1) << 31) && need_attr < (size_t(1) << 31), ErrorCode::kInvalidSize,
          "BaryInterpolator: more than 2^31 floats per call");
  cl_kernel k = rt_.kernel("body_posmap", "skirt_body_posmap_interp");
  set_args(k, cl_int(num_points_), cl_int(C), cl_int(frames), faces_, point_face_, point_bary_, attr,
           cl_int(attr_frame_stride), out, cl_int(out_frame_stride), cl_int(point_stride), cl_int(channel_stride),
           cl_int(normalize ? 1 : 0));
  launch2d(rt_, k, N, static_cast<size_t>(frames), 64, 1);
}

}  // namespace skirt::body
