// procedural_uv.cpp: part labels from face centroids against skeleton-placed planes, a few rounds of
// majority voting to smooth ragged cuts, stray islands merged into their neighbours, then the atlas.
#include "body/procedural_uv.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "body/mesh_ops.hpp"

namespace skirt::body {
namespace {

// Parts: the torso becomes charts 0-3 (below/above the waist, front/back), part p > 0 charts 2p+2, 2p+3.
enum Part { kTorso, kHead, kArmL, kArmR, kHandL, kHandR, kLegL, kLegR, kFootL, kFootR, kNumParts };
static_assert(2 * (kNumParts + 1) == kProceduralCharts, "two charts per part, the torso split in four");

// Face-to-face adjacency through edges (3 neighbours per face on a closed manifold, -1 if missing).
std::vector<int> face_neighbors(const std::vector<int>& f) {
  std::vector<std::tuple<int, int, int>> he;
  for (size_t t = 0; t < f.size() / 3; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = f[3 * t + k], b = f[3 * t + (k + 1) % 3];
      he.emplace_back(std::min(a, b), std::max(a, b), int(3 * t + k));
    }
  std::sort(he.begin(), he.end());
  std::vector<int> nb(f.size(), -1);
  for (size_t i = 0; i + 1 < he.size(); ++i)
    if (std::get<0>(he[i]) == std::get<0>(he[i + 1]) && std::get<1>(he[i]) == std::get<1>(he[i + 1])) {
      nb[std::get<2>(he[i])] = std::get<2>(he[i + 1]) / 3;
      nb[std::get<2>(he[i + 1])] = std::get<2>(he[i]) / 3;
    }
  return nb;
}

ChartFrame frame(Vec3f o, Vec3f axis, Vec3f ref) {
  ChartFrame fr;
  const float oo[3] = {o.x, o.y, o.z}, aa[3] = {axis.x, axis.y, axis.z}, rr[3] = {ref.x, ref.y, ref.z};
  std::copy(oo, oo + 3, fr.origin), std::copy(aa, aa + 3, fr.axis), std::copy(rr, rr + 3, fr.ref);
  return fr;
}

}  // namespace

std::vector<int> segment_procedural_charts(const ProceduralShape& shape, const TriMesh& m,
                                           std::vector<ChartFrame>& frames) {
  const auto& J = shape.joints;
  const float s = shape.scale;
  const float y_leg = shape.crotch_height() - 0.015f * s, y_foot = J[7].y + 0.045f * s, y_neck = J[12].y + 0.01f * s;
  const float x_arm = J[16].x + 0.04f * s, x_hand = J[20].x + 0.01f * s, y_arm = J[16].y - 0.15f * s;
  // Frames: origin on the part's axis; the half a face belongs to is the sign of (centroid - origin).ref.
  // The torso is also split at the waist so its two halves stay short enough to unroll well.
  const float y_waist = J[3].y;
  frames.assign(kProceduralCharts, ChartFrame{});
  auto set_pair = [&](int chart, Vec3f o, Vec3f axis, Vec3f ref) {
    frames[chart] = frame(o, axis, ref);
    frames[chart + 1] = frame(o, axis, {-ref.x, -ref.y, -ref.z});
  };
  const float zt = -0.015f * s;
  set_pair(0, {0, 0, zt}, {0, 1, 0}, {0, 0, 1});  // torso below the waist
  set_pair(2, {0, 0, zt}, {0, 1, 0}, {0, 0, 1});  // torso above the waist
  set_pair(4, {0, J[15].y, 0.f}, {0, 1, 0}, {0, 0, 1});
  for (int side = 0; side < 2; ++side) {
    const float sx = side ? -1.f : 1.f;
    const Vec3f sh = J[16 + side], wr = J[20 + side], hip = J[1 + side], an = J[7 + side], ft = J[10 + side];
    set_pair(6 + 2 * side, {sh.x, sh.y, -0.027f * s}, {sx, 0, 0}, {0, 0, 1});
    set_pair(10 + 2 * side, {wr.x, J[22].y, J[22].z}, {sx, 0, 0}, {0, 1, 0});
    set_pair(14 + 2 * side, {0.5f * (hip.x + an.x), 0.f, -0.01f * s}, {0, 1, 0}, {0, 0, 1});
    set_pair(18 + 2 * side, {0.5f * (an.x + ft.x), an.y, 0.f}, {0, 0, 1}, {sx, 0, 0});
  }
  const int nf = m.num_faces();
  std::vector<int> part(nf), label(nf);
  for (int t = 0; t < nf; ++t) {
    float c[3] = {0, 0, 0};
    for (int k = 0; k < 3; ++k)
      for (int q = 0; q < 3; ++q) c[q] += m.v[3 * m.f[3 * t + k] + q] / 3.f;
    const float ax = std::fabs(c[0]);
    const int side = c[0] < 0;
    int p;
    if (ax > x_hand && c[1] > y_arm)
      p = kHandL + side;
    else if (ax > x_arm && c[1] > y_arm)
      p = kArmL + side;
    else if (c[1] > y_neck)
      p = kHead;
    else if (c[1] < y_foot)
      p = kFootL + side;
    else if (c[1] < y_leg)
      p = kLegL + side;
    else
      p = kTorso;
    part[t] = p;
    int chart = p == kTorso ? (c[1] > y_waist ? 2 : 0) : 2 * p + 2;
    const ChartFrame& fr = frames[chart];
    const float d =
        (c[0] - fr.origin[0]) * fr.ref[0] + (c[1] - fr.origin[1]) * fr.ref[1] + (c[2] - fr.origin[2]) * fr.ref[2];
    label[t] = chart + (d < 0);
  }
  // Majority vote: a face whose two or three neighbours agree on another label joins them.
  const auto nb = face_neighbors(m.f);
  for (int pass = 0; pass < 4; ++pass) {
    std::vector<int> next = label;
    for (int t = 0; t < nf; ++t) {
      const int a = label[nb[3 * t]], b = label[nb[3 * t + 1]], c = label[nb[3 * t + 2]];
      if ((a == b || a == c) && a != label[t]) next[t] = a;
      if (b == c && b != label[t]) next[t] = b;
    }
    label.swap(next);
  }
  // Islands: every chart keeps its largest edge-connected piece; other pieces join the neighbouring
  // label they share most edges with. Repeat until each chart is one piece.
  for (int round = 0; round < 20; ++round) {
    std::vector<int> comp(nf, -1), comp_label, comp_size;
    for (int t = 0; t < nf; ++t) {
      if (comp[t] >= 0) continue;
      const int id = int(comp_size.size());
      comp_label.push_back(label[t]);
      comp_size.push_back(0);
      std::vector<int> stack = {t};
      comp[t] = id;
      while (!stack.empty()) {
        const int x = stack.back();
        stack.pop_back();
        ++comp_size[id];
        for (int k = 0; k < 3; ++k) {
          const int y = nb[3 * x + k];
          if (y >= 0 && comp[y] < 0 && label[y] == label[x]) comp[y] = id, stack.push_back(y);
        }
      }
    }
    std::vector<int> best(kProceduralCharts, -1);
    for (int c = 0; c < int(comp_size.size()); ++c)
      if (best[comp_label[c]] < 0 || comp_size[c] > comp_size[best[comp_label[c]]]) best[comp_label[c]] = c;
    bool changed = false;
    for (int c = 0; c < int(comp_size.size()); ++c) {
      if (best[comp_label[c]] == c) continue;
      std::vector<int> votes(kProceduralCharts, 0);
      for (int t = 0; t < nf; ++t)
        if (comp[t] == c)
          for (int k = 0; k < 3; ++k)
            if (comp[nb[3 * t + k]] != c) ++votes[label[nb[3 * t + k]]];
      const int to = int(std::max_element(votes.begin(), votes.end()) - votes.begin());
      for (int t = 0; t < nf; ++t)
        if (comp[t] == c) label[t] = to;
      changed = true;
    }
    if (!changed) break;
  }
  return label;
}

UvAtlas make_procedural_uv_atlas(const ProceduralShape& shape, const TriMesh& mesh) {
  std::vector<ChartFrame> frames;
  const auto label = segment_procedural_charts(shape, mesh, frames);
  // 2/256: charts stay two pixels apart at 256^2 and one at 128^2, so bilinear lookups do not mix charts.
  return build_uv_atlas(mesh.v, mesh.f, label, frames, 2.f / 256.f);
}

}  // namespace skirt::body
