// scan.hpp: what a scanner gives for one frame: points with normals sampled evenly over the outer
// clothed surface. Body skin inside a garment (each garment's surface closed by fans over its openings,
// tested by ray parity) and garment layers inside an outer garment are hidden; garments contribute their
// outer side. Raw mode then removes what no viewpoint sees (z-buffers from a ring of cameras: under the
// arms, between the legs, the soles) and a few random patches, like a real capture.
#pragma once

#include <cstdint>
#include <vector>

#include "synth/garment.hpp"

namespace skirt::synth {

struct ScanOptions {
  int points = 40000;              // clean-scan size (raw scans keep the same density, so they hold fewer)
  bool raw = false;                // cut scanner holes
  int views = 16;                  // raw: cameras on two rings around the subject
  int resolution = 320;            // raw: z-buffer pixels per side
  float depth_tolerance = 0.012f;  // raw: metres
  int patches = 4;                 // raw: random missing patches
  float patch_radius = 0.06f;      // raw: metres (each patch 0.5-1.5x this)
};

struct ScanCloud {
  std::vector<float> points;   // N*3
  std::vector<float> normals;  // N*3, unit, outward
  int hidden_unseen = 0;       // raw: points no camera saw
  int hidden_patches = 0;      // raw: points in missing patches
};

// One surface of the frame: vertices (V*3) and counter-clockwise faces.
struct ScanMesh {
  const std::vector<float>* vertices = nullptr;
  const std::vector<int>* faces = nullptr;
};

// body: the posed body; garments[i] with positions garment_vertices[i] (inner layers first).
// Deterministic from `seed`. Throws kInvalidArgument for bad options or kInvalidValue when the visible
// surface is empty.
ScanCloud sample_scan(const ScanMesh& body, const std::vector<Garment>& garments,
                      const std::vector<std::vector<float>>& garment_vertices, const ScanOptions& options,
                      uint64_t seed);

// Ray-parity inside test against a closed (possibly self-intersecting) triangle surface, with vertical
// rays through a 2-D grid over x/z. Used to hide what a garment encloses.
class VerticalParity {
 public:
  VerticalParity(const std::vector<float>& points, const std::vector<int>& tris, float cell = 0.02f);
  // True when a ray up or a ray down from p crosses the surface an odd number of times.
  bool inside(const float* p) const;

 private:
  std::vector<float> p_;
  std::vector<int> t_;
  float lo_[2] = {0, 0}, cell_ = 0.02f;
  int nx_ = 1, nz_ = 1;
  std::vector<uint32_t> start_;
  std::vector<int> items_;
};

}  // namespace skirt::synth
