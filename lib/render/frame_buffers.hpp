// frame_buffers.hpp: the renderer's per-pixel buffers between rasterising and shading (front depth and
// blended normal sums), and the screen-space hole filling that runs on them. Internal to lib/render.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace skirt::render {

struct FrameBuffers {
  int width = 0, height = 0;
  std::vector<float> depth;     // front depth per pixel; +inf where no splat covers it
  std::vector<int64_t> normal;  // 3 per pixel: fixed-point weighted normal sums (empty when rendering without normals)

  FrameBuffers(int w, int h, bool with_normals)
      : width(w),
        height(h),
        depth(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity()),
        normal(with_normals ? 3 * static_cast<size_t>(w) * h : 0, 0) {}
  bool covered(size_t p) const { return depth[p] < std::numeric_limits<float>::infinity(); }
};

// Fills the pixels that see a farther surface, or the background, through a gap between splats: a
// pixel is a hole when, in at least 3 of the 4 axis directions, the nearest of the next `reach_px`
// pixels is more than `depth_gap` nearer the camera than it. A hole takes the least of those depths
// and the sum of those pixels' normals. Gaps that are open on two sides (between an arm and the
// torso) or wider than 2 * reach_px stay. All holes are found before any is written, so the result
// does not depend on the order pixels are visited in.
void fill_holes(FrameBuffers& fb, int reach_px, float depth_gap);

}  // namespace skirt::render
