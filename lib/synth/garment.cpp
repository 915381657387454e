// garment.cpp: the procedural garments. Ring garments (skirts, dress) follow the convex envelope of the
// body's horizontal slices (its support function, so one ring encloses both legs) plus ease, and flare
// below the hips; offset garments (T-shirt, trousers) copy a region of the body surface, push it out
// along the normals and smooth it. Pins take the skinning weights of the nearest body vertex.
#include "synth/garment.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numeric>

#include "base/error.hpp"
#include "body/mesh_normals.hpp"
#include "body/posing.hpp"
#include "synth/motion.hpp"

namespace skirt::synth {

namespace {

constexpr float kPi = 3.14159265358979f;

struct Landmarks {
  float waist_y, hip_y, knee_y, ankle_y, chest_y, shoulder_y, shoulder_x, elbow_x, neck_y, neck_z;
};

int joint_index(const body::BodyModel& m, const char* name) {
  for (size_t j = 0; j < m.joint_names.size(); ++j)
    if (m.joint_names[j] == name) return static_cast<int>(j);
  fail(ErrorCode::kInvalidArgument,
       std::string("make_outfit: body model '") + m.name + "' has no joint '" + name + "' (SMPL joint names required)");
}

Landmarks landmarks(const body::BodyModel& m) {
  auto J = [&](const char* n, int k) { return m.rest_joints[joint_index(m, n) * 3 + k]; };
  Landmarks L;
  L.hip_y = J("left_hip", 1);
  L.waist_y = 0.5f * (J("pelvis", 1) + J("spine1", 1)) + 0.02f;
  L.knee_y = J("left_knee", 1);
  L.ankle_y = J("left_ankle", 1);
  L.shoulder_y = J("left_shoulder", 1);
  L.shoulder_x = J("left_shoulder", 0);
  L.elbow_x = J("left_elbow", 0);
  L.chest_y = L.shoulder_y - 0.09f;
  L.neck_y = J("neck", 1);
  L.neck_z = J("neck", 2);
  return L;
}

// Per body vertex: 1 if its dominant joint belongs to an arm (collar excluded) or the head.
std::vector<char> limb_mask(const body::BodyModel& m, bool arms, bool head) {
  const int J = m.num_joints;
  std::vector<char> mask(m.num_vertices, 0);
  for (int v = 0; v < m.num_vertices; ++v) {
    const float* w = &m.weights[static_cast<size_t>(v) * J];
    const int j = static_cast<int>(std::max_element(w, w + J) - w);
    const std::string& n = m.joint_names[j];
    const bool is_arm = n.find("shoulder") != std::string::npos || n.find("elbow") != std::string::npos ||
                        n.find("wrist") != std::string::npos || n.find("hand") != std::string::npos;
    const bool is_head = n == "head";
    mask[v] = (arms && is_arm) || (head && is_head);
  }
  return mask;
}

// The body in the build pose (the neutral stance): posed vertices and normals, and the joint transforms
// that map canonical points into it.
struct BuildBody {
  const body::BodyModel& m;
  std::vector<float> v, n, A;  // V*3, V*3, J*16
};

BuildBody build_body(const body::BodyModel& m) {
  body::PoseBatch b;
  b.frames = 1;
  b.poses = neutral_pose(m);
  const body::PosedMeshes posed = body::pose_cpu(m, b);
  const body::JointTransforms jt = body::forward_kinematics(m, b);
  return {m, posed.vertices, posed.normals, jt.A};
}

int nearest_vertex(const BuildBody& bb, const float* p) {
  const body::BodyModel& m = bb.m;
  int best = 0;
  float bd = 1e30f;
  for (int v = 0; v < m.num_vertices; ++v) {
    const float dx = bb.v[v * 3] - p[0], dy = bb.v[v * 3 + 1] - p[1], dz = bb.v[v * 3 + 2] - p[2];
    const float d = dx * dx + dy * dy + dz * dz;
    if (d < bd) bd = d, best = v;
  }
  return best;
}

// Pins take the weights of their body vertex (nearest, or the one they were offset from); their
// canonical positions undo the build pose's blended transform.
void set_pins(const BuildBody& bb, Garment& g, const std::vector<int>& pins, const std::vector<int>& source) {
  const body::BodyModel& m = bb.m;
  const int J = m.num_joints;
  g.pins = pins;
  g.pin_weights.clear();
  g.pin_rest.clear();
  for (size_t i = 0; i < pins.size(); ++i) {
    const int b = source.empty() ? nearest_vertex(bb, &g.rest[pins[i] * 3]) : source[pins[i]];
    const float* w = &m.weights[static_cast<size_t>(b) * J];
    g.pin_weights.insert(g.pin_weights.end(), w, w + J);
    Eigen::Matrix4d T = Eigen::Matrix4d::Zero();
    for (int j = 0; j < J; ++j)
      for (int e = 0; e < 16; ++e) T(e / 4, e % 4) += w[j] * bb.A[j * 16 + e];
    T(3, 3) = 1.0;
    const float* x = &g.rest[pins[i] * 3];
    const Eigen::Vector4d c = T.inverse() * Eigen::Vector4d(x[0], x[1], x[2], 1.0);
    g.pin_rest.insert(g.pin_rest.end(),
                      {static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z())});
  }
}

void finish(Garment& g) {
  g.openings = boundary_groups(g.num_vertices(), g.faces);
  std::vector<int> group(g.num_vertices(), -1);
  for (size_t k = 0; k < g.openings.size(); ++k)
    for (int v : g.openings[k]) group[v] = static_cast<int>(k);
  // Each boundary edge (a -> b as its face lists it) gets a cap triangle (b, a, centre).
  std::map<std::pair<int, int>, int> uses;
  for (size_t f = 0; f < g.faces.size(); f += 3)
    for (int e = 0; e < 3; ++e) {
      int a = g.faces[f + e], b = g.faces[f + (e + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  g.cap_faces.clear();
  for (size_t f = 0; f < g.faces.size(); f += 3)
    for (int e = 0; e < 3; ++e) {
      int a = g.faces[f + e], b = g.faces[f + (e + 1) % 3];
      if (uses[{std::min(a, b), std::max(a, b)}] == 1)
        g.cap_faces.insert(g.cap_faces.end(), {b, a, g.num_vertices() + group[a]});
    }
}

struct RingSpec {
  std::string name;
  float y_top, y_bottom, y_flare;  // flare (monotone widening) below y_flare
  int around;
  float dy;
  float ease_top, ease, flare;     // metres, metres, radial metres per metre of drop
  std::vector<float> pin_heights;  // rings within dy/2 of these heights are pinned (plus the top band)
  float pin_band;                  // rings with y > y_top - pin_band are pinned
};

Garment ring_garment(const BuildBody& bb, const RingSpec& s) {
  const body::BodyModel& m = bb.m;
  const std::vector<float>& bv = bb.v;
  const auto excluded = limb_mask(m, true, true);
  // The vertical axis of the rings: the centre of the body's z-extent at the top ring.
  float zlo = 1e9f, zhi = -1e9f;
  for (int v = 0; v < m.num_vertices; ++v)
    if (!excluded[v] && std::abs(bv[v * 3 + 1] - s.y_top) < 0.03f)
      zlo = std::min(zlo, bv[v * 3 + 2]), zhi = std::max(zhi, bv[v * 3 + 2]);
  const float cz = zlo < zhi ? 0.5f * (zlo + zhi) : 0.f;
  const int rings = std::max(2, static_cast<int>(std::lround((s.y_top - s.y_bottom) / s.dy)) + 1);
  const float dy = (s.y_top - s.y_bottom) / (rings - 1);
  const int n = s.around;
  Garment g;
  g.name = s.name;
  g.skirt = true;
  std::vector<float> prev(n, 0.f), cur(n);
  std::vector<int> pins;
  for (int i = 0; i < rings; ++i) {
    const float y = s.y_top - i * dy;
    const float win = std::max(0.015f, 0.6f * dy);
    // Support function of the slice: h(θ) = max over slab vertices of their projection on u(θ).
    std::fill(cur.begin(), cur.end(), 0.03f);
    for (int v = 0; v < m.num_vertices; ++v) {
      if (excluded[v] || std::abs(bv[v * 3 + 1] - y) > win) continue;
      const float x = bv[v * 3], z = bv[v * 3 + 2] - cz;
      for (int k = 0; k < n; ++k) {
        const float th = 2.f * kPi * k / n;
        cur[k] = std::max(cur[k], x * std::sin(th) + z * std::cos(th));
      }
    }
    const float ease = i == 0 ? s.ease_top : s.ease;
    for (int k = 0; k < n; ++k) {
      cur[k] += ease;
      if (i > 0 && y < s.y_flare) cur[k] = std::max(cur[k], prev[k] + s.flare * dy);
      if (i > 0 && y < s.y_flare) cur[k] = std::max(cur[k], prev[k]);
    }
    // θ = 0 faces +z; x = r sin θ so that increasing k runs from +z towards +x.
    for (int k = 0; k < n; ++k) {
      const float th = 2.f * kPi * k / n;
      g.rest.insert(g.rest.end(), {cur[k] * std::sin(th), y, cz + cur[k] * std::cos(th)});
    }
    bool pinned = y > s.y_top - s.pin_band - 1e-4f;
    for (float h : s.pin_heights) pinned = pinned || std::abs(y - h) <= 0.5f * dy + 1e-4f;
    if (pinned)
      for (int k = 0; k < n; ++k) pins.push_back(i * n + k);
    prev = cur;
  }
  for (int i = 0; i + 1 < rings; ++i)
    for (int k = 0; k < n; ++k) {
      const int a = i * n + k, b = i * n + (k + 1) % n, c = a + n, d = b + n;
      g.faces.insert(g.faces.end(), {a, c, b, b, c, d});  // outward (see the ring orientation above)
    }
  set_pins(bb, g, pins, {});
  finish(g);
  return g;
}

// Keeps the faces whose corners are all selected, drops dangling faces (two or three boundary edges)
// and small pieces, and reindexes. `source` receives the body vertex of each garment vertex.
void extract_region(const body::BodyModel& m, const std::vector<char>& sel, std::vector<int>& faces,
                    std::vector<int>& source) {
  std::vector<int> f;
  for (int t = 0; t < m.num_faces(); ++t) {
    const int* c = &m.faces[t * 3];
    if (sel[c[0]] && sel[c[1]] && sel[c[2]]) f.insert(f.end(), c, c + 3);
  }
  for (int pass = 0; pass < 4; ++pass) {
    std::map<std::pair<int, int>, int> uses;
    for (size_t i = 0; i < f.size(); i += 3)
      for (int e = 0; e < 3; ++e) {
        int a = f[i + e], b = f[i + (e + 1) % 3];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    std::vector<int> kept;
    for (size_t i = 0; i < f.size(); i += 3) {
      int boundary = 0;
      for (int e = 0; e < 3; ++e) {
        int a = f[i + e], b = f[i + (e + 1) % 3];
        boundary += uses[{std::min(a, b), std::max(a, b)}] == 1;
      }
      if (boundary < 2) kept.insert(kept.end(), f.begin() + i, f.begin() + i + 3);
    }
    if (kept.size() == f.size()) break;
    f.swap(kept);
  }
  // Largest vertex-connected piece.
  std::vector<int> parent(m.num_vertices);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  for (size_t i = 0; i < f.size(); i += 3) {
    parent[root(f[i])] = root(f[i + 1]);
    parent[root(f[i])] = root(f[i + 2]);
  }
  std::map<int, int> size;
  for (size_t i = 0; i < f.size(); i += 3) ++size[root(f[i])];
  int best = -1, bs = 0;
  for (auto& [r, c] : size)
    if (c > bs) bs = c, best = r;
  std::vector<int> remap(m.num_vertices, -1);
  faces.clear();
  source.clear();
  for (size_t i = 0; i < f.size(); i += 3) {
    if (root(f[i]) != best) continue;
    for (int e = 0; e < 3; ++e) {
      int v = f[i + e];
      if (remap[v] < 0) remap[v] = static_cast<int>(source.size()), source.push_back(v);
      faces.push_back(remap[v]);
    }
  }
}

// Taubin smoothing (λ|μ) of positions over the mesh's one-rings; shrinks little.
void taubin(std::vector<float>& p, const std::vector<int>& faces, int iterations) {
  const int V = static_cast<int>(p.size() / 3);
  std::vector<std::vector<int>> nb(V);
  for (size_t i = 0; i < faces.size(); i += 3)
    for (int e = 0; e < 3; ++e) {
      int a = faces[i + e], b = faces[i + (e + 1) % 3];
      nb[a].push_back(b);
      nb[b].push_back(a);
    }
  for (auto& l : nb) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  std::vector<float> q(p.size());
  for (int it = 0; it < 2 * iterations; ++it) {
    const float w = (it % 2 == 0) ? 0.5f : -0.53f;
    for (int v = 0; v < V; ++v) {
      float c[3] = {0, 0, 0};
      for (int u : nb[v])
        for (int k = 0; k < 3; ++k) c[k] += p[u * 3 + k];
      for (int k = 0; k < 3; ++k)
        q[v * 3 + k] = nb[v].empty() ? p[v * 3 + k] : p[v * 3 + k] + w * (c[k] / nb[v].size() - p[v * 3 + k]);
    }
    p.swap(q);
  }
}

float clamp01(float x) { return std::clamp(x, 0.f, 1.f); }

// Selection and offsets are evaluated on canonical positions (so "sleeve = |x| < ..." holds in the
// T-pose frame); the surface is copied from the build pose.
Garment offset_garment(const BuildBody& bb, const std::string& name, const std::function<bool(const float*)>& sel_fn,
                       const std::function<float(const float*)>& offset_fn,
                       const std::function<bool(const float*, const float*)>& pin_fn, float thickness) {
  const body::BodyModel& m = bb.m;
  const auto excluded = limb_mask(m, false, true);
  std::vector<char> sel(m.num_vertices);
  for (int v = 0; v < m.num_vertices; ++v) sel[v] = !excluded[v] && sel_fn(&m.vertices[v * 3]);
  Garment g;
  g.name = name;
  g.thickness = thickness;
  std::vector<int> source;
  extract_region(m, sel, g.faces, source);
  std::vector<float> normals;
  body::compute_vertex_normals(m.vertices, m.faces, normals);  // canonical, for the pin rule
  for (int b : source) {
    const float* p = &bb.v[b * 3];
    const float* n = &bb.n[b * 3];
    const float off = offset_fn(&m.vertices[b * 3]);
    g.rest.insert(g.rest.end(), {p[0] + off * n[0], p[1] + off * n[1], p[2] + off * n[2]});
  }
  taubin(g.rest, g.faces, 6);
  std::vector<int> pins;
  for (size_t i = 0; i < source.size(); ++i)
    if (pin_fn(&m.vertices[source[i] * 3], &normals[source[i] * 3])) pins.push_back(static_cast<int>(i));
  set_pins(bb, g, pins, source);
  finish(g);
  return g;
}

// A top (offset of the torso and upper arms): where it ends and how far it stands off the body.
struct TopSpec {
  const char* name;
  float hem_drop;      // hem height below the hip joints (m)
  float sleeve_reach;  // sleeve end as a fraction of the shoulder -> elbow span
  float neck_drop, neck_radius;
  float base, down, hem, sleeve;  // offsets (m): everywhere, below the shoulders, towards the hem, on sleeves
  bool hem_quadratic;             // the hem offset grows with the square of the way down (a flare)
  float thickness;
};

// The T-shirt: short sleeves, close to the body, the hem above the hips.
constexpr TopSpec kTshirt = {"tshirt", 0.06f, 0.45f, 0.06f, 0.085f, 0.008f, 0.012f, 0.025f, 0.02f, false, 0.006f};
// The loose jacket: sleeves past the elbow, a wide neck, standing off the chest by 3 cm and flaring to
// 7 cm at a hem 8 cm below the hip joints (just above the legs' branch point), so it hangs over the
// buttocks and the tops of both thighs.
constexpr TopSpec kJacket = {"jacket", 0.08f, 1.25f, 0.08f, 0.1f, 0.01f, 0.02f, 0.04f, 0.028f, true, 0.007f};

Garment top_garment(const BuildBody& bb, const Landmarks& L, const TopSpec& t) {
  const float hem_y = L.hip_y - t.hem_drop, top_y = L.shoulder_y + 0.15f;  // the neck hole and head mask cut the top
  const float sleeve_x = L.shoulder_x + t.sleeve_reach * (L.elbow_x - L.shoulder_x);
  return offset_garment(
      bb, t.name,
      [&](const float* p) {
        const float r = std::hypot(p[0], p[2] - L.neck_z);
        const bool neck_hole = p[1] > L.neck_y - t.neck_drop && r < t.neck_radius;
        return p[1] >= hem_y && p[1] <= top_y && std::abs(p[0]) <= sleeve_x && !neck_hole;
      },
      [&](const float* p) {
        const float sleeve = clamp01((std::abs(p[0]) - L.shoulder_x) / 0.08f);
        const float down = clamp01((L.shoulder_y + 0.04f - p[1]) / 0.15f);
        const float hem = clamp01((L.chest_y - p[1]) / (L.chest_y - hem_y));
        return t.base + (1.f - sleeve) * (t.down * down + t.hem * (t.hem_quadratic ? hem * hem : hem)) +
               sleeve * t.sleeve;
      },
      [&](const float* p, const float* n) {
        return n[1] > 0.55f && p[1] > L.shoulder_y - 0.02f && std::abs(p[0]) < L.shoulder_x + 0.03f;
      },
      t.thickness);
}

}  // namespace

const char* outfit_name(OutfitKind kind) {
  switch (kind) {
    case OutfitKind::kShortSkirt:
      return "short_skirt";
    case OutfitKind::kLongSkirt:
      return "long_skirt";
    case OutfitKind::kLongDress:
      return "long_dress";
    case OutfitKind::kTshirtTrousers:
      return "tshirt_trousers";
    case OutfitKind::kJacketTrousers:
      return "jacket_trousers";
  }
  return "?";
}

OutfitKind parse_outfit(const std::string& name) {
  for (OutfitKind k : {OutfitKind::kShortSkirt, OutfitKind::kLongSkirt, OutfitKind::kLongDress,
                       OutfitKind::kTshirtTrousers, OutfitKind::kJacketTrousers})
    if (name == outfit_name(k)) return k;
  fail(ErrorCode::kInvalidArgument,
       "unknown outfit '" + name + "' (valid: short_skirt, long_skirt, long_dress, tshirt_trousers, jacket_trousers)");
}

Outfit make_outfit(const body::BodyModel& m, OutfitKind kind, float res) {
  require(res >= 0.3f && res <= 3.f && std::isfinite(res), ErrorCode::kInvalidArgument,
          "make_outfit: resolution must be in [0.3, 3]");
  require(m.num_vertices > 0 && static_cast<int>(m.weights.size()) == m.num_vertices * m.num_joints,
          ErrorCode::kInvalidArgument, "make_outfit: body model without vertices or skinning weights");
  const Landmarks L = landmarks(m);
  const BuildBody bb = build_body(m);
  Outfit o;
  o.kind = kind;
  auto around = [&](int n) { return std::max(24, static_cast<int>(std::lround(n * res))); };
  switch (kind) {
    case OutfitKind::kShortSkirt:
      o.garments.push_back(ring_garment(bb, {"short_skirt",
                                             L.waist_y,
                                             L.hip_y + 0.5f * (L.knee_y - L.hip_y),
                                             L.hip_y,
                                             around(96),
                                             0.02f / res,
                                             0.007f,
                                             0.012f,
                                             0.22f,
                                             {},
                                             0.015f}));
      break;
    case OutfitKind::kLongSkirt:
      o.garments.push_back(ring_garment(bb, {"long_skirt",
                                             L.waist_y,
                                             L.ankle_y + 0.07f,
                                             L.hip_y,
                                             around(136),
                                             0.024f / res,
                                             0.007f,
                                             0.012f,
                                             0.42f,
                                             {},
                                             0.015f}));
      break;
    case OutfitKind::kLongDress:
      o.garments.push_back(ring_garment(bb, {"long_dress",
                                             L.chest_y,
                                             L.ankle_y + 0.07f,
                                             L.hip_y,
                                             around(120),
                                             0.024f / res,
                                             0.008f,
                                             0.01f,
                                             0.3f,
                                             {L.waist_y},
                                             0.02f}));
      break;
    case OutfitKind::kTshirtTrousers:
    case OutfitKind::kJacketTrousers: {
      const bool jacket = kind == OutfitKind::kJacketTrousers;
      const float waist_y = L.waist_y, ankle_cut = L.ankle_y + 0.05f;
      o.garments.push_back(offset_garment(
          bb, "trousers", [&](const float* p) { return p[1] <= waist_y && p[1] >= ankle_cut; },
          [&](const float* p) {
            return 0.008f + 0.004f * clamp01((waist_y - p[1]) / 0.1f) +
                   0.018f * clamp01((L.hip_y - p[1]) / (L.hip_y - L.ankle_y));
          },
          [&](const float* p, const float*) { return p[1] > waist_y - 0.025f; }, 0.005f));
      o.garments.push_back(top_garment(bb, L, jacket ? kJacket : kTshirt));
      break;
    }
  }
  return o;
}

void closed_surface(const Garment& g, const std::vector<float>& v, std::vector<float>& points, std::vector<int>& tris) {
  const int V = g.num_vertices();
  require(static_cast<int>(v.size()) == V * 3, ErrorCode::kInvalidSize, "closed_surface: vertex count mismatch");
  points = v;
  for (const auto& op : g.openings) {
    float c[3] = {0, 0, 0};
    for (int i : op)
      for (int k = 0; k < 3; ++k) c[k] += v[i * 3 + k];
    for (int k = 0; k < 3; ++k) points.push_back(c[k] / op.size());
  }
  tris = g.faces;
  tris.insert(tris.end(), g.cap_faces.begin(), g.cap_faces.end());
}

int count_components(int num_vertices, const std::vector<int>& faces) {
  std::vector<int> parent(num_vertices);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  std::vector<char> used(num_vertices, 0);
  for (size_t i = 0; i < faces.size(); i += 3) {
    for (int e = 0; e < 3; ++e) used[faces[i + e]] = 1;
    parent[root(faces[i])] = root(faces[i + 1]);
    parent[root(faces[i])] = root(faces[i + 2]);
  }
  int n = 0;
  for (int v = 0; v < num_vertices; ++v) n += used[v] && root(v) == v;
  return n;
}

std::vector<std::vector<int>> boundary_groups(int num_vertices, const std::vector<int>& faces) {
  std::map<std::pair<int, int>, int> uses;
  for (size_t i = 0; i < faces.size(); i += 3)
    for (int e = 0; e < 3; ++e) {
      int a = faces[i + e], b = faces[i + (e + 1) % 3];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  std::vector<int> parent(num_vertices);
  std::iota(parent.begin(), parent.end(), 0);
  std::function<int(int)> root = [&](int x) { return parent[x] == x ? x : parent[x] = root(parent[x]); };
  std::vector<char> on(num_vertices, 0);
  for (auto& [e, c] : uses)
    if (c == 1) {
      on[e.first] = on[e.second] = 1;
      parent[root(e.first)] = root(e.second);
    }
  std::map<int, int> id;
  std::vector<std::vector<int>> groups;
  for (int v = 0; v < num_vertices; ++v) {
    if (!on[v]) continue;
    auto it = id.find(root(v));
    if (it == id.end()) it = id.emplace(root(v), static_cast<int>(groups.size())).first, groups.emplace_back();
    groups[it->second].push_back(v);
  }
  return groups;
}

}  // namespace skirt::synth
