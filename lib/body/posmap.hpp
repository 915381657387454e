// posmap.hpp: UV position maps and the fixed query set (method.md §1).
//
// The UV atlas is rasterised once per resolution R (it does not depend on the pose): each pixel gets
// the face whose UV triangle covers the pixel centre and the barycentrics of that centre. A posmap of a
// posed mesh is then the barycentric interpolation of the posed vertices at every covered pixel
// (background 0), so the query set and the posmaps agree exactly.
//
// Image conventions (as POP/SkiRT's posmaps):
//   - pixel (row r, col c), pixel index r*R + c, row 0 at the top. Its centre in UV is
//     u = (c + 0.5)/R, v = 1 − (r + 0.5)/R (v up, as .obj vt): the v flip v -> 1 − v maps the atlas
//     to image rows ('flip_pix_coords_up_down').
//   - posmaps are stored [R][R][3] (row, col, xyz), like the data files' posmap128/posmap256.
//   - coverage test in fixed point: atlas UVs are rounded to 1/256 pixel, edge functions are exact
//     64-bit integers, edges are inclusive and the lowest face id wins ties, so the device and CPU
//     rasterisers agree bit for bit on coverage. Degenerate (zero-area) UV triangles cover nothing.
//
// Query set: the covered pixels in row-major order, each as (face, barycentric). Its UV is SkiRT's
// exactly (lib/train.py with align_corners): uv_img = bary·vt with v flipped, then
//   uv_snap = round(pix_coord_convert(uv_img, resl=256) * 255) / 255,
//   pix_coord_convert(x, 256) = (x − 1/512) · 256/255 (pixel-centre -> pixel-corner convention),
// with round-half-to-even like torch.round. The reference uses resl=256 and 255 at every query
// resolution, so we do too: at R=256 the snapped UV of pixel c is exactly c/255, the pixel's own
// centre in align_corners=True grid_sample coordinates; at R=128 the formula lands on a 256-grid
// point (2c/255, the even neighbour of the tie 2c+0.5). We evaluate it on the exact pixel centre
// (not on the float bary·vt, whose last-bit noise would decide the R=128 ties at random).
// uv_grid = 2·uv_snap − 1 in [−1, 1] (x = column, y = row), ready for the networks' grid sampling.
#pragma once

#include <vector>

#include "body/body_model.hpp"
#include "runtime/buffer.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::body {

// Pixel -> (face, barycentric) of a UV atlas at one resolution.
struct UvRaster {
  int resolution = 0;       // R
  std::vector<int> face;    // R*R, −1 = background
  std::vector<float> bary;  // R*R*3 (0 on background), weights of the face's corners in faces[] order
  int covered() const;      // number of pixels with face ≥ 0
};

// The fixed query set: covered pixels of a raster in row-major order.
struct QuerySet {
  int resolution = 0;
  std::vector<int> pixel;      // Q pixel indices r*R + c
  std::vector<int> face;       // Q
  std::vector<float> bary;     // Q*3
  std::vector<float> uv;       // Q*2 snapped image-space UV in [0,1] (x = column, y = row)
  std::vector<float> uv_grid;  // Q*2 = 2·uv − 1, in [−1,1]
  int size() const { return static_cast<int>(face.size()); }
};

// The 24.8 fixed-point pixel coordinates of the atlas at resolution R: x = u·R·256, y = (1 − v)·R·256,
// rounded (T*2 ints). Shared by both rasterisers. Throws kInvalidArgument for R outside [1, 4096].
std::vector<int> uv_fixed_point(const BodyModel& model, int resolution);

// CPU reference rasteriser; checks uv/uv_faces sizes and index ranges (kInvalidSize / kInvalidValue).
UvRaster rasterize_uv_cpu(const BodyModel& model, int resolution);
// The same on the device (kernels/body_posmap.cl); bit-identical face ids, barycentrics to fp32 rounding.
UvRaster rasterize_uv_device(Runtime& rt, const BodyModel& model, int resolution);

// The query set of a raster; UVs as documented above.
QuerySet make_query_set(const UvRaster& raster);
// SkiRT's snapping of one image-space UV coordinate (see the header comment).
float snap_query_uv(float x);
// A query set at arbitrary surface points (face, barycentric), e.g. adaptive upsampling's new samples:
// UVs interpolated from the atlas and mapped as snap_query_uv maps pixel centres, without the
// rounding. pixel is -1 and resolution 0 (no raster). kInvalidSize / kInvalidValue for bad inputs.
QuerySet make_query_set_at(const BodyModel& model, const std::vector<int>& face, const std::vector<float>& bary);

// CPU reference: interpolate per-vertex attributes (frames × V × C, or one shared V × C set when
// frame_stride is 0) at (face, bary) points; face < 0 gives zeros. Output [frames][N][C].
// normalize: rescale each output vector to unit length (normals).
std::vector<float> interpolate_cpu(const std::vector<int>& faces, const float* attributes, int num_vertices,
                                   int channels, int frames, const std::vector<int>& point_face,
                                   const std::vector<float>& point_bary, bool normalize);

// CPU reference posmap of one posed mesh (V*3 vertices): [R][R][3], background 0.
std::vector<float> posmap_cpu(const BodyModel& model, const UvRaster& raster, const float* vertices);

// Device interpolation at a fixed set of (face, barycentric) points: the posmap pixels of a raster or
// the queries of a query set. Uploads faces and points once.
class BaryInterpolator {
 public:
  BaryInterpolator(Runtime& rt, const BodyModel& model, const std::vector<int>& point_face,
                   const std::vector<float>& point_bary);
  static BaryInterpolator for_posmap(Runtime& rt, const BodyModel& model, const UvRaster& raster);
  static BaryInterpolator for_queries(Runtime& rt, const BodyModel& model, const QuerySet& queries);

  int num_points() const { return num_points_; }

  // attributes: frames × V × C floats (attr_frame_stride = V*C) or one shared V × C set (stride 0).
  // Writes out[f*out_frame_stride + n*point_stride + c*channel_stride]; the defaults give [f][N][C]
  // (a posmap [R][R][3] per frame when built for_posmap). Channel-first [f][C][N] is
  // point_stride = 1, channel_stride = N (for_posmap: the UNet's [f][3][R][R] input with
  // out_frame_stride = 3·R², point_stride = 1, channel_stride = R²). `out` is reallocated when too small.
  void interpolate(const Buffer& attributes, int channels, int frames, size_t attr_frame_stride, Buffer& out,
                   bool normalize = false, size_t out_frame_stride = 0, size_t point_stride = 0,
                   size_t channel_stride = 1);

 private:
  Runtime& rt_;
  int num_vertices_ = 0;
  int num_points_ = 0;
  Buffer faces_, point_face_, point_bary_;
};

}  // namespace skirt::body
