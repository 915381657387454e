// frame_buffers.cpp: screen-space hole filling on the renderer's depth and normal buffers.
#include "render/frame_buffers.hpp"

#include <algorithm>
#include <limits>

namespace skirt::render {

namespace {

struct Fill {
  size_t pixel;
  float depth;
  int64_t normal[3];
};

}  // namespace

void fill_holes(FrameBuffers& fb, int reach_px, float depth_gap) {
  if (reach_px < 1) return;
  const int W = fb.width, H = fb.height;
  const bool with_normals = !fb.normal.empty();
  const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
  // A hole lies inside the bounding box of the covered pixels (outside it at most one direction has any).
  int x0 = W, x1 = -1, y0 = H, y1 = -1;
  for (int y = 0; y < H; ++y) {
    const float* row = &fb.depth[static_cast<size_t>(y) * W];
    int first = 0, last = W - 1;
    while (first < W && !(row[first] < std::numeric_limits<float>::infinity())) ++first;
    if (first == W) continue;
    while (!(row[last] < std::numeric_limits<float>::infinity())) --last;
    x0 = std::min(x0, first), x1 = std::max(x1, last), y0 = std::min(y0, y), y1 = y;
  }
  // Find every hole first (reading only), then write: the result cannot depend on the visiting order.
  std::vector<std::vector<Fill>> fills(H);
#pragma omp parallel for schedule(static)
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const size_t p = static_cast<size_t>(y) * W + x;
      const float zp = fb.depth[p];
      int found = 0;
      Fill f{p, zp, {0, 0, 0}};
      for (int d = 0; d < 4; ++d) {
        // The nearest pixel along this direction (the first of equals) must be nearer than p by the gap.
        size_t best = p;
        for (int s = 1; s <= reach_px; ++s) {
          const int qx = x + s * dx[d], qy = y + s * dy[d];
          if (qx < 0 || qx >= W || qy < 0 || qy >= H) break;
          const size_t q = static_cast<size_t>(qy) * W + qx;
          if (fb.depth[q] < fb.depth[best]) best = q;
        }
        if (fb.depth[best] + depth_gap < zp) {  // false when nothing along it is covered
          ++found;
          f.depth = std::min(f.depth, fb.depth[best]);
          for (int c = 0; with_normals && c < 3; ++c) f.normal[c] += fb.normal[3 * best + c];
        }
        if (found + (3 - d) < 3) break;  // 3 of 4 can no longer be reached
      }
      if (found >= 3) fills[y].push_back(f);
    }
  }
  for (const std::vector<Fill>& row : fills) {
    for (const Fill& f : row) {
      fb.depth[f.pixel] = f.depth;
      for (int c = 0; with_normals && c < 3; ++c) fb.normal[3 * f.pixel + c] = f.normal[c];
    }
  }
}

}  // namespace skirt::render
