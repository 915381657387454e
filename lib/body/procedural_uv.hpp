// procedural_uv.hpp: the procedural body's UV atlas: faces are cut into body parts by planes placed
// from the skeleton (head, torso, arms, hands, legs, feet), each part is halved through its axis
// (front/back, or top/bottom for the hands, inner/outer for the feet; the torso also at the waist) so
// every chart is a disk: 22 charts.
#pragma once

#include "body/mesh_marching_cubes.hpp"
#include "body/mesh_uv_charts.hpp"
#include "body/procedural_shape.hpp"

namespace skirt::body {

constexpr int kProceduralCharts = 22;

// Chart label per face (0..kProceduralCharts-1) and the frame each chart is unrolled in.
std::vector<int> segment_procedural_charts(const ProceduralShape& shape, const TriMesh& mesh,
                                           std::vector<ChartFrame>& frames);

UvAtlas make_procedural_uv_atlas(const ProceduralShape& shape, const TriMesh& mesh);

}  // namespace skirt::body
