// mesh_renderer.cpp: render_mesh: per triangle, project its corners, walk its pixel bounding box with
// edge functions (pixel centres, top-left rule not needed: a shared edge drawn twice at equal depth is
// harmless), depth-test with perspective-correct interpolation, and keep the pixel's normal; then shade.
#include "render/mesh_renderer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "base/error.hpp"

namespace skirt::render {
namespace {
unsigned char to_byte(float c) { return static_cast<unsigned char>(std::clamp(c, 0.f, 1.f) * 255.f + 0.5f); }
}  // namespace

Image render_mesh(const std::vector<float>& v, const std::vector<int>& f, const std::vector<float>& normals,
                  const Camera& camera, const RenderOptions& o) {
  require(v.size() % 3 == 0 && f.size() % 3 == 0, ErrorCode::kInvalidSize,
          "render_mesh: vertex and face arrays must hold multiples of 3 values");
  require(normals.empty() || normals.size() == v.size(), ErrorCode::kInvalidSize,
          "render_mesh: normals must be empty or one per vertex");
  require(o.ambient >= 0.f && o.ambient <= 1.f, ErrorCode::kInvalidArgument, "render_mesh: ambient must be in [0, 1]");
  require(finite3(o.light_dir.data()) && norm(o.light_dir) > 0.f, ErrorCode::kInvalidArgument,
          "render_mesh: light_dir must be finite and non-zero");
  const ViewTransform view = ViewTransform::from(camera);
  const int W = view.width, H = view.height;
  const int nv = static_cast<int>(v.size() / 3);
  for (int i : f) require(i >= 0 && i < nv, ErrorCode::kInvalidArgument, "render_mesh: face index out of range");
  std::vector<Vec3> cam(nv);
  std::vector<float> sx(nv), sy(nv);
  std::vector<char> ok(nv);
  for (int i = 0; i < nv; ++i) {
    const float* p = v.data() + 3 * i;
    ok[i] = finite3(p);
    if (!ok[i]) continue;
    cam[i] = view.to_camera(p);
    ok[i] = cam[i][2] > 1e-6f;
    if (ok[i]) view.to_pixel(cam[i], &sx[i], &sy[i]);
  }
  std::vector<float> zbuf(static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  std::vector<Vec3> nbuf(static_cast<size_t>(W) * H, Vec3{0.f, 0.f, 0.f});
  const int nf = static_cast<int>(f.size() / 3);
  for (int t = 0; t < nf; ++t) {
    const int a = f[3 * t], b = f[3 * t + 1], c = f[3 * t + 2];
    if (!ok[a] || !ok[b] || !ok[c]) continue;
    const float area = (sx[b] - sx[a]) * (sy[c] - sy[a]) - (sx[c] - sx[a]) * (sy[b] - sy[a]);
    if (!(std::fabs(area) > 1e-12f)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({sx[a], sx[b], sx[c]}))));
    const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({sx[a], sx[b], sx[c]}))));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({sy[a], sy[b], sy[c]}))));
    const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({sy[a], sy[b], sy[c]}))));
    const float* pa = v.data() + 3 * a;
    const float* pb = v.data() + 3 * b;
    const float* pc = v.data() + 3 * c;
    const Vec3 fn = normalized(
        cross(Vec3{pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]}, Vec3{pc[0] - pa[0], pc[1] - pa[1], pc[2] - pa[2]}));
    const float iza = 1.f / cam[a][2], izb = 1.f / cam[b][2], izc = 1.f / cam[c][2];
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const float px = static_cast<float>(x) + 0.5f, py = static_cast<float>(y) + 0.5f;
        const float wa = ((sx[b] - px) * (sy[c] - py) - (sx[c] - px) * (sy[b] - py)) / area;
        const float wb = ((sx[c] - px) * (sy[a] - py) - (sx[a] - px) * (sy[c] - py)) / area;
        const float wc = 1.f - wa - wb;
        if (wa < 0.f || wb < 0.f || wc < 0.f) continue;
        const float iz = wa * iza + wb * izb + wc * izc;  // 1/depth is linear in screen space
        const float z = 1.f / iz;
        const size_t pix = static_cast<size_t>(y) * W + x;
        if (!(z < zbuf[pix])) continue;
        zbuf[pix] = z;
        if (normals.empty()) {
          nbuf[pix] = fn;
        } else {
          Vec3 n{0.f, 0.f, 0.f};
          const int idx[3] = {a, b, c};
          const float w[3] = {wa * iza / iz, wb * izb / iz, wc * izc / iz};
          for (int k = 0; k < 3; ++k)
            for (int d = 0; d < 3; ++d) n[d] += w[k] * normals[3 * idx[k] + d];
          nbuf[pix] = norm(n) > 0.f ? normalized(n) : fn;
        }
      }
  }
  // The light turns with the camera (camera-space direction, as the point renderer).
  const Vec3 ld = normalized(Vec3{o.light_dir[0], o.light_dir[1], o.light_dir[2]});
  const Vec3 light = normalized(add(add(scale(view.right, ld[0]), scale(view.up, ld[1])), scale(view.forward, -ld[2])));
  Image img(W, H);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t pix = static_cast<size_t>(y) * W + x;
      Vec3 rgb;
      if (std::isinf(zbuf[pix])) {
        rgb = o.background;
      } else if (o.shading == RenderOptions::kNormalColor) {
        const Vec3& n = nbuf[pix];
        rgb = {n[0] * 0.5f + 0.5f, n[1] * 0.5f + 0.5f, n[2] * 0.5f + 0.5f};
      } else {
        rgb = scale(o.albedo, o.ambient + (1.f - o.ambient) * std::fabs(dot(nbuf[pix], light)));
      }
      unsigned char* out = img.pixel(x, y);
      out[0] = to_byte(rgb[0]);
      out[1] = to_byte(rgb[1]);
      out[2] = to_byte(rgb[2]);
      out[3] = 255;
    }
  return img;
}

}  // namespace skirt::render
