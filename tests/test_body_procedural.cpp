// test_body_procedural.cpp: the built-in procedural body (mesh topology, orientation, bounds, legs,
// skinning weights, joint regressor, UV atlas, shape parameters, determinism) and its mesh helpers
// (marching cubes, topology checks, vertex normals). With SKIRT_DUMP=<folder> the default body is
// also written there as body.obj (with vt) and body.png (front, side and UV views) for a visual check.
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "body/mesh_marching_cubes.hpp"
#include "body/mesh_normals.hpp"
#include "body/mesh_ops.hpp"
#include "body/mesh_topology.hpp"
#include "body/mesh_uv_pack.hpp"
#include "body/procedural_body.hpp"
#include "body/procedural_shape.hpp"
#include "test_support.hpp"

namespace skirt::body {
namespace {

// The default body, generated once per process (timed in wall-clock and process CPU seconds).
const BodyModel& default_body(double* wall_seconds = nullptr, double* cpu_seconds = nullptr) {
  static double wall = 0, cpu = 0;
  static const BodyModel b = [] {
    const auto t0 = std::chrono::steady_clock::now();
    const std::clock_t c0 = std::clock();
    BodyModel m = make_procedural_body();
    cpu = double(std::clock() - c0) / CLOCKS_PER_SEC;
    wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return m;
  }();
  if (wall_seconds) *wall_seconds = wall;
  if (cpu_seconds) *cpu_seconds = cpu;
  return b;
}

// Pixels of a res x res grid whose centre is strictly inside a UV triangle, counted per pixel; flips
// counts triangles with non-positive UV area.
std::vector<int> rasterise_uv(const BodyModel& b, int res, int* flips) {
  std::vector<int> count(size_t(res) * res, 0);
  *flips = 0;
  for (int t = 0; t < b.num_faces(); ++t) {
    const float* p[3];
    for (int k = 0; k < 3; ++k) p[k] = &b.uvs[2 * size_t(b.uv_faces[3 * t + k])];
    const double area = (double(p[1][0]) - p[0][0]) * (double(p[2][1]) - p[0][1]) -
                        (double(p[1][1]) - p[0][1]) * (double(p[2][0]) - p[0][0]);
    if (!(area > 0)) {
      ++*flips;
      continue;
    }
    const int x0 = std::max(0, int(std::floor(std::min({p[0][0], p[1][0], p[2][0]}) * res)));
    const int x1 = std::min(res - 1, int(std::max({p[0][0], p[1][0], p[2][0]}) * res));
    const int y0 = std::max(0, int(std::floor(std::min({p[0][1], p[1][1], p[2][1]}) * res)));
    const int y1 = std::min(res - 1, int(std::max({p[0][1], p[1][1], p[2][1]}) * res));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = (x + 0.5) / res, py = (y + 0.5) / res;
        double w[3];
        for (int k = 0; k < 3; ++k) {
          const float *a = p[(k + 1) % 3], *c = p[(k + 2) % 3];
          w[k] = ((a[0] - px) * (c[1] - py) - (a[1] - py) * (c[0] - px)) / area;
        }
        if (w[0] > 0 && w[1] > 0 && w[2] > 0) ++count[size_t(y) * res + x];
      }
  }
  return count;
}

int covered(const std::vector<int>& count) {
  return int(std::count_if(count.begin(), count.end(), [](int c) { return c > 0; }));
}

double signed_volume(const std::vector<float>& v, const std::vector<int>& f) {
  double vol = 0;
  for (size_t t = 0; t < f.size(); t += 3) {
    const float *a = &v[3 * f[t]], *b = &v[3 * f[t + 1]], *c = &v[3 * f[t + 2]];
    vol += (double(a[0]) * (double(b[1]) * c[2] - double(b[2]) * c[1]) -
            double(a[1]) * (double(b[0]) * c[2] - double(b[2]) * c[0]) +
            double(a[2]) * (double(b[0]) * c[1] - double(b[1]) * c[0])) /
           6.0;
  }
  return vol;
}

void extent(const BodyModel& b, int axis, float* lo, float* hi) {
  *lo = 1e9f, *hi = -1e9f;
  for (int i = 0; i < b.num_vertices; ++i)
    *lo = std::min(*lo, b.vertices[3 * i + axis]), *hi = std::max(*hi, b.vertices[3 * i + axis]);
}

// Edge-connected pieces of the faces lying entirely below height y.
int pieces_below(const BodyModel& b, float y) {
  std::vector<int> lower;
  for (int t = 0; t < b.num_faces(); ++t) {
    bool below = true;
    for (int k = 0; k < 3; ++k) below = below && b.vertices[3 * b.faces[3 * t + k] + 1] < y;
    if (below) lower.insert(lower.end(), b.faces.begin() + 3 * t, b.faces.begin() + 3 * t + 3);
  }
  int pieces = 0;
  face_components(lower, b.num_vertices, &pieces);
  return pieces;
}

// Closest point on the nearest bone of the shape.
void nearest_bone_point(const ProceduralShape& s, const float* p, float* out) {
  float best = 1e30f;
  for (const auto& bone : s.bones) {
    const float d[3] = {bone.b.x - bone.a.x, bone.b.y - bone.a.y, bone.b.z - bone.a.z};
    const float q[3] = {p[0] - bone.a.x, p[1] - bone.a.y, p[2] - bone.a.z};
    const float l2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    const float t = std::clamp(l2 > 0 ? (q[0] * d[0] + q[1] * d[1] + q[2] * d[2]) / l2 : 0.f, 0.f, 1.f);
    const float c[3] = {bone.a.x + t * d[0], bone.a.y + t * d[1], bone.a.z + t * d[2]};
    const float dist = (p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) + (p[2] - c[2]) * (p[2] - c[2]);
    if (dist < best) best = dist, std::copy(c, c + 3, out);
  }
}

// Writes body.obj and body.png (flat-shaded front and side views, UV wireframe) into SKIRT_DUMP.
void dump_body(const BodyModel& b, const std::string& dir) {
  FILE* fo = std::fopen((dir + "/body.obj").c_str(), "w");
  ASSERT_NE(fo, nullptr);
  for (int i = 0; i < b.num_vertices; ++i)
    std::fprintf(fo, "v %.6f %.6f %.6f\n", b.vertices[3 * i], b.vertices[3 * i + 1], b.vertices[3 * i + 2]);
  for (size_t i = 0; i < b.uvs.size(); i += 2) std::fprintf(fo, "vt %.6f %.6f\n", b.uvs[i], b.uvs[i + 1]);
  for (int t = 0; t < b.num_faces(); ++t)
    std::fprintf(fo, "f %d/%d %d/%d %d/%d\n", b.faces[3 * t] + 1, b.uv_faces[3 * t] + 1, b.faces[3 * t + 1] + 1,
                 b.uv_faces[3 * t + 1] + 1, b.faces[3 * t + 2] + 1, b.uv_faces[3 * t + 2] + 1);
  std::fclose(fo);
  const int n = 512, w = 3 * n;
  std::vector<unsigned char> img(size_t(3) * w * n, 255);
  std::vector<float> depth(size_t(w) * n, -1e9f);
  for (int view = 0; view < 2; ++view)
    for (int t = 0; t < b.num_faces(); ++t) {
      float p[3][3];
      for (int k = 0; k < 3; ++k) {
        const float* v = &b.vertices[3 * b.faces[3 * t + k]];
        const float right = view == 0 ? v[0] : v[2], depthv = view == 0 ? v[2] : -v[0];
        p[k][0] = view * n + n / 2 + right * n * 0.52f, p[k][1] = n / 2 - (v[1] + 0.085f) * n * 0.52f, p[k][2] = depthv;
      }
      const float area = (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0]);
      if (area >= 0) continue;  // back face (screen y points down)
      const float* a = &b.vertices[3 * b.faces[3 * t]];
      const float* bb = &b.vertices[3 * b.faces[3 * t + 1]];
      const float* c = &b.vertices[3 * b.faces[3 * t + 2]];
      float nrm[3] = {(bb[1] - a[1]) * (c[2] - a[2]) - (bb[2] - a[2]) * (c[1] - a[1]),
                      (bb[2] - a[2]) * (c[0] - a[0]) - (bb[0] - a[0]) * (c[2] - a[2]),
                      (bb[0] - a[0]) * (c[1] - a[1]) - (bb[1] - a[1]) * (c[0] - a[0])};
      const float len = std::sqrt(nrm[0] * nrm[0] + nrm[1] * nrm[1] + nrm[2] * nrm[2]) + 1e-20f;
      const float shade = 0.2f + 0.8f * std::fabs(view == 0 ? nrm[2] : nrm[0]) / len;
      const int x0 = std::max(0, int(std::min({p[0][0], p[1][0], p[2][0]}))),
                x1 = std::min(w - 1, int(std::max({p[0][0], p[1][0], p[2][0]})) + 1);
      const int y0 = std::max(0, int(std::min({p[0][1], p[1][1], p[2][1]}))),
                y1 = std::min(n - 1, int(std::max({p[0][1], p[1][1], p[2][1]})) + 1);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          const float px = x + 0.5f, py = y + 0.5f;
          const float w0 = ((p[1][0] - px) * (p[2][1] - py) - (p[1][1] - py) * (p[2][0] - px)) / area;
          const float w1 = ((p[2][0] - px) * (p[0][1] - py) - (p[2][1] - py) * (p[0][0] - px)) / area;
          const float w2 = 1 - w0 - w1;
          const float z = w0 * p[0][2] + w1 * p[1][2] + w2 * p[2][2];
          if (w0 < 0 || w1 < 0 || w2 < 0 || z <= depth[size_t(y) * w + x]) continue;
          depth[size_t(y) * w + x] = z;
          for (int k = 0; k < 3; ++k) img[3 * (size_t(y) * w + x) + k] = static_cast<unsigned char>(255 * shade);
        }
    }
  for (int t = 0; t < b.num_faces(); ++t)
    for (int k = 0; k < 3; ++k) {
      const float* a = &b.uvs[2 * b.uv_faces[3 * t + k]];
      const float* c = &b.uvs[2 * b.uv_faces[3 * t + (k + 1) % 3]];
      for (int s = 0; s <= 16; ++s) {
        const float u = a[0] + (c[0] - a[0]) * s / 16.f, v = a[1] + (c[1] - a[1]) * s / 16.f;
        const int x = std::min(n - 1, int(u * n)), y = std::min(n - 1, int((1 - v) * n));
        unsigned char* px = &img[3 * (size_t(y) * w + 2 * n + x)];
        px[0] = 40, px[1] = 60, px[2] = 160;
      }
    }
  FILE* fp = std::fopen((dir + "/body.png").c_str(), "wb");
  ASSERT_NE(fp, nullptr);
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  png_init_io(png, fp);
  png_set_IHDR(png, info, w, n, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < n; ++y) png_write_row(png, &img[3 * size_t(y) * w]);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(fp);
}

TEST(ProceduralBody, GeneratesQuicklyAndDumpsOnRequest) {
  double wall = 0, cpu = 0;
  const BodyModel& b = default_body(&wall, &cpu);
  std::printf("procedural body: %d vertices, %d faces, %zu uvs, generated in %.3f s (%.3f s CPU)\n", b.num_vertices,
              b.num_faces(), b.uvs.size() / 2, wall, cpu);
  EXPECT_LT(cpu, 2.0);  // CPU time: wall time depends on what else the machine runs
  const char* dump = std::getenv("SKIRT_DUMP");
  if (dump && *dump) dump_body(b, dump);
}

TEST(ProceduralBody, Deterministic) {
  const BodyModel& a = default_body();
  const BodyModel b = make_procedural_body();
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0;
  };
  EXPECT_TRUE(same(a.vertices, b.vertices));
  EXPECT_TRUE(same(a.faces, b.faces));
  EXPECT_TRUE(same(a.uvs, b.uvs));
  EXPECT_TRUE(same(a.uv_faces, b.uv_faces));
  EXPECT_TRUE(same(a.weights, b.weights));
  EXPECT_TRUE(same(a.joint_regressor, b.joint_regressor));
  EXPECT_TRUE(same(a.rest_joints, b.rest_joints));
}

TEST(ProceduralBody, SizesAndSkeleton) {
  const BodyModel& b = default_body();
  EXPECT_EQ(b.name, "procedural");
  EXPECT_GE(b.num_vertices, 5000);
  EXPECT_LE(b.num_vertices, 9000);
  EXPECT_EQ(b.num_joints, 24);
  EXPECT_EQ(b.vertices.size(), 3 * size_t(b.num_vertices));
  EXPECT_EQ(b.weights.size(), 24 * size_t(b.num_vertices));
  EXPECT_EQ(b.joint_regressor.size(), 24 * size_t(b.num_vertices));
  EXPECT_EQ(b.uv_faces.size(), b.faces.size());
  EXPECT_EQ(b.num_shape, 0);
  EXPECT_EQ(b.num_pose_basis, 0);
  const std::vector<int> smpl_parents = {-1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
                                         9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
  EXPECT_EQ(b.parents, smpl_parents);
  ASSERT_EQ(b.joint_names.size(), 24u);
  EXPECT_EQ(b.joint_names[0], "pelvis");
  EXPECT_EQ(b.joint_names[16], "left_shoulder");
  EXPECT_EQ(b.joint_names[23], "right_hand");
  // SMPL's left is +x; the pelvis is at the origin; the head is above the neck, knees below the hips.
  for (int left : {1, 4, 7, 10, 13, 16, 18, 20, 22}) {
    EXPECT_GT(b.rest_joints[3 * left], 0.f) << b.joint_names[left];
    EXPECT_NEAR(b.rest_joints[3 * left], -b.rest_joints[3 * (left + 1)], 1e-3f) << b.joint_names[left];
  }
  EXPECT_NEAR(b.rest_joints[1], 0.f, 1e-4f);
  EXPECT_GT(b.rest_joints[3 * 15 + 1], b.rest_joints[3 * 12 + 1]);
  EXPECT_LT(b.rest_joints[3 * 4 + 1], b.rest_joints[3 * 1 + 1]);
  EXPECT_GT(b.rest_joints[3 * 20], b.rest_joints[3 * 18]);  // T-pose: wrist further out than elbow
}

TEST(ProceduralBody, ClosedSphereManifoldOutwardNormals) {
  const BodyModel& b = default_body();
  const MeshTopology t = analyse_topology(b.faces, b.num_vertices);
  EXPECT_EQ(t.num_vertices, b.num_vertices);
  EXPECT_EQ(t.boundary_edges, 0);
  EXPECT_EQ(t.nonmanifold_edges, 0);
  EXPECT_EQ(t.misoriented_edges, 0);
  EXPECT_EQ(t.nonmanifold_vertices, 0);
  EXPECT_EQ(t.degenerate_faces, 0);
  EXPECT_EQ(t.components, 1);
  EXPECT_EQ(t.euler, 2);
  const double vol = signed_volume(b.vertices, b.faces);
  std::printf("volume %.4f m^3\n", vol);
  EXPECT_GT(vol, 0.04);  // an adult of 1.70 m: about 0.06 m^3
  EXPECT_LT(vol, 0.10);
  // Vertex normals point away from the nearest bone.
  std::vector<float> n;
  compute_vertex_normals(b.vertices, b.faces, n);
  const ProceduralShape s = make_procedural_shape({});
  int away = 0;
  for (int i = 0; i < b.num_vertices; ++i) {
    float c[3];
    nearest_bone_point(s, &b.vertices[3 * i], c);
    double d = 0;
    for (int k = 0; k < 3; ++k) d += n[3 * i + k] * (b.vertices[3 * i + k] - c[k]);
    away += d > 0;
  }
  std::printf("normals away from the nearest bone: %d / %d\n", away, b.num_vertices);
  EXPECT_GE(away, int(0.99 * b.num_vertices));
  // No face is degenerate in 3D (smoothing kept triangles open).
  double min_area = 1e9;
  for (int t = 0; t < b.num_faces(); ++t) {
    const float *p = &b.vertices[3 * b.faces[3 * t]], *q = &b.vertices[3 * b.faces[3 * t + 1]],
                *r = &b.vertices[3 * b.faces[3 * t + 2]];
    const double e1[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, e2[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    min_area = std::min(min_area, 0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]));
  }
  EXPECT_GT(min_area, 1e-9);
}

TEST(ProceduralBody, InsideTheLbsFieldGrid) {
  const BodyModel& b = default_body();
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) extent(b, k, &lo[k], &hi[k]);
  std::printf("bounds x [%.3f, %.3f] y [%.3f, %.3f] z [%.3f, %.3f]\n", lo[0], hi[0], lo[1], hi[1], lo[2], hi[2]);
  EXPECT_GE(lo[0], -1.f);
  EXPECT_LE(hi[0], 1.f);
  EXPECT_GE(lo[1], -1.f);
  EXPECT_LE(hi[1], 1.f);
  EXPECT_GE(lo[2], -0.4f);
  EXPECT_LE(hi[2], 0.4f);
  EXPECT_NEAR(hi[1] - lo[1], 1.70f, 0.02f);
  EXPECT_GT(hi[0] - lo[0], 1.5f);  // arms out
  EXPECT_GT(hi[2], 0.12f);         // toes point forward (+z)
}

TEST(ProceduralBody, LegsAreSeparateBelowTheCrotch) {
  const BodyModel& b = default_body();
  // The field's crotch (1 cm lower for the mesh's smoothing); the mesh must agree: faces crossing the
  // mid-plane exist within 2 cm above that line and none below it.
  const float crotch = make_procedural_shape({}).crotch_height() - 0.01f;
  std::printf("crotch at y = %.3f\n", crotch + 0.01f);
  EXPECT_LT(crotch, -0.1f);
  EXPECT_GT(crotch, -0.3f);
  int spanning = 0, spanning_above = 0;
  for (int t = 0; t < b.num_faces(); ++t) {
    bool below = true, near = true, pos = false, neg = false;
    for (int k = 0; k < 3; ++k) {
      const float* v = &b.vertices[3 * b.faces[3 * t + k]];
      below = below && v[1] < crotch;
      near = near && v[1] >= crotch && v[1] < crotch + 0.02f;
      (v[0] > 0 ? pos : neg) = true;
    }
    spanning += below && pos && neg;
    spanning_above += near && pos && neg;
  }
  EXPECT_EQ(spanning, 0);
  EXPECT_GT(spanning_above, 0);
  EXPECT_EQ(pieces_below(b, crotch), 2);
}

TEST(ProceduralBody, SkinningWeights) {
  const BodyModel& b = default_body();
  const int nv = b.num_vertices;
  int up_to_three = 0, bad_rows = 0, negative = 0, cross_leg = 0;
  for (int i = 0; i < nv; ++i) {
    double s = 0;
    int used = 0;
    for (int j = 0; j < 24; ++j) {
      const float w = b.weights[24 * size_t(i) + j];
      s += w;
      used += w > 0;
      negative += w < 0;
    }
    bad_rows += std::fabs(s - 1.0) > 1e-5;
    up_to_three += used <= 3;
    const float x = b.vertices[3 * i];
    for (int j : x > 0 ? std::vector<int>{2, 5, 8, 11} : std::vector<int>{1, 4, 7, 10})
      cross_leg += b.weights[24 * size_t(i) + j] > 0;
  }
  std::printf("vertices with at most 3 joints: %d / %d\n", up_to_three, nv);
  EXPECT_EQ(bad_rows, 0);
  EXPECT_EQ(negative, 0);
  EXPECT_EQ(cross_leg, 0);
  EXPECT_GE(up_to_three, int(0.75 * nv));
  // Each joint dominates somewhere, and the dominant joint of a vertex near a joint's bone is plausible:
  // the fingertip belongs to the hand, the crown to the head, the toe tip to the foot.
  std::vector<int> dominant_count(24, 0);
  auto dominant = [&](int i) {
    return int(std::max_element(b.weights.begin() + 24 * size_t(i), b.weights.begin() + 24 * size_t(i) + 24) -
               (b.weights.begin() + 24 * size_t(i)));
  };
  for (int i = 0; i < nv; ++i) ++dominant_count[dominant(i)];
  for (int j = 0; j < 24; ++j) EXPECT_GT(dominant_count[j], 0) << b.joint_names[j];
  int xmax = 0, ymax = 0, zmax = 0;
  for (int i = 0; i < nv; ++i) {
    if (b.vertices[3 * i] > b.vertices[3 * xmax]) xmax = i;
    if (b.vertices[3 * i + 1] > b.vertices[3 * ymax + 1]) ymax = i;
    if (b.vertices[3 * i + 2] > b.vertices[3 * zmax + 2]) zmax = i;
  }
  EXPECT_EQ(dominant(xmax), 22);
  EXPECT_EQ(dominant(ymax), 15);
  EXPECT_TRUE(dominant(zmax) == 10 || dominant(zmax) == 11);
  // Smooth: across every edge, weights change by at most 0.5.
  float max_jump = 0;
  for (int t = 0; t < b.num_faces(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int p = b.faces[3 * t + k], q = b.faces[3 * t + (k + 1) % 3];
      for (int j = 0; j < 24; ++j)
        max_jump = std::max(max_jump, std::fabs(b.weights[24 * size_t(p) + j] - b.weights[24 * size_t(q) + j]));
    }
  std::printf("largest weight change across an edge: %.3f\n", max_jump);
  EXPECT_LT(max_jump, 0.5f);
}

TEST(ProceduralBody, JointRegressorReproducesRestJoints) {
  const BodyModel& b = default_body();
  const ProceduralShape s = make_procedural_shape({});
  const int nv = b.num_vertices;
  double worst = 0, worst_design = 0;
  for (int j = 0; j < 24; ++j) {
    double acc[3] = {0, 0, 0}, sum = 0;
    for (int i = 0; i < nv; ++i) {
      const double r = b.joint_regressor[size_t(j) * nv + i];
      sum += r;
      for (int k = 0; k < 3; ++k) acc[k] += r * b.vertices[3 * i + k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-5) << b.joint_names[j];
    EXPECT_GE(
        *std::min_element(b.joint_regressor.begin() + size_t(j) * nv, b.joint_regressor.begin() + size_t(j + 1) * nv),
        0.f)
        << b.joint_names[j];
    const float design[3] = {s.joints[j].x, s.joints[j].y, s.joints[j].z};
    for (int k = 0; k < 3; ++k) {
      worst = std::max(worst, std::fabs(acc[k] - b.rest_joints[3 * j + k]));
      worst_design = std::max(worst_design, std::fabs(double(b.rest_joints[3 * j + k]) - design[k]));
    }
  }
  std::printf("regressor: |R v - J| <= %.2e, |J - designed joints| <= %.2e\n", worst, worst_design);
  EXPECT_LT(worst, 1e-5);
  EXPECT_LT(worst_design, 1e-5);
}

TEST(ProceduralBody, UvAtlasWithoutOverlapsOrFlips) {
  const BodyModel& b = default_body();
  for (float u : b.uvs) {
    ASSERT_GE(u, 0.f);
    ASSERT_LE(u, 1.f);
  }
  for (int i : b.uv_faces) {
    ASSERT_GE(i, 0);
    ASSERT_LT(size_t(i), b.uvs.size() / 2);
  }
  int flips = 0;
  const auto c512 = rasterise_uv(b, 512, &flips);
  const int twice = int(std::count_if(c512.begin(), c512.end(), [](int c) { return c > 1; }));
  EXPECT_EQ(flips, 0);
  EXPECT_EQ(twice, 0);
  const int p128 = covered(rasterise_uv(b, 128, &flips)), p256 = covered(rasterise_uv(b, 256, &flips));
  std::printf("UV pixels covered: %d at 128^2 (%.1f %%), %d at 256^2 (%.1f %%), %.1f %% at 512^2\n", p128,
              100.0 * p128 / (128 * 128), p256, 100.0 * p256 / (256 * 256), 100.0 * covered(c512) / (512 * 512));
  EXPECT_GE(p128, int(0.4 * 128 * 128));
  EXPECT_GE(p256, int(0.4 * 256 * 256));
  // Seams duplicate UVs: more UVs than vertices, every vertex has at least one.
  EXPECT_GT(b.uvs.size() / 2, size_t(b.num_vertices));
  // Texel density is roughly uniform: the UV/3D area ratio of the middle 90 % of faces spans < 12x.
  std::vector<double> ratio;
  for (int t = 0; t < b.num_faces(); ++t) {
    const float *p = &b.vertices[3 * b.faces[3 * t]], *q = &b.vertices[3 * b.faces[3 * t + 1]],
                *r = &b.vertices[3 * b.faces[3 * t + 2]];
    const double e1[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, e2[3] = {r[0] - p[0], r[1] - p[1], r[2] - p[2]};
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    const float *a = &b.uvs[2 * b.uv_faces[3 * t]], *bb = &b.uvs[2 * b.uv_faces[3 * t + 1]],
                *c = &b.uvs[2 * b.uv_faces[3 * t + 2]];
    const double uv_area = 0.5 * ((bb[0] - a[0]) * (c[1] - a[1]) - (bb[1] - a[1]) * (c[0] - a[0]));
    ratio.push_back(uv_area / (0.5 * std::sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2])));
  }
  std::sort(ratio.begin(), ratio.end());
  const double spread = ratio[size_t(0.95 * ratio.size())] / ratio[size_t(0.05 * ratio.size())];
  std::printf("UV/3D area ratio, 95th / 5th percentile: %.2f\n", spread);
  EXPECT_LT(spread, 12.0);
}

TEST(ProceduralBody, ShapeParameters) {
  const BodyModel& base = default_body();
  float lo, hi;
  for (float h : {1.5f, 1.85f}) {
    ProceduralBodyParams p;
    p.height = h;
    const BodyModel b = make_procedural_body(p);
    extent(b, 1, &lo, &hi);
    EXPECT_NEAR(hi - lo, h, 0.015f * h) << "height " << h;
    EXPECT_EQ(analyse_topology(b.faces, b.num_vertices).euler, 2);
    EXPECT_NEAR(b.num_vertices, base.num_vertices, 0.15 * base.num_vertices);
  }
  const double v0 = signed_volume(base.vertices, base.faces);
  ProceduralBodyParams g;
  g.girth = 1.2f;
  const BodyModel thick = make_procedural_body(g);
  extent(thick, 1, &lo, &hi);
  EXPECT_NEAR(hi - lo, 1.70f, 0.03f);
  EXPECT_GT(signed_volume(thick.vertices, thick.faces), 1.2 * v0);
  // Wider hips: a larger half-width around the pelvis (y in [-0.15, 0]).
  auto hip_width = [](const BodyModel& b) {
    float w = 0;
    for (int i = 0; i < b.num_vertices; ++i)
      if (b.vertices[3 * i + 1] > -0.15f && b.vertices[3 * i + 1] < 0.f) w = std::max(w, std::fabs(b.vertices[3 * i]));
    return w;
  };
  ProceduralBodyParams hp;
  hp.hips = 1.25f;
  const BodyModel wide = make_procedural_body(hp);
  EXPECT_GT(hip_width(wide), hip_width(base) + 0.02f);
  for (const BodyModel* b : {&thick, &wide}) {
    const float crotch = make_procedural_shape(b == &thick ? g : hp).crotch_height() - 0.01f;
    EXPECT_EQ(pieces_below(*b, crotch), 2);  // legs still apart
    const MeshTopology t = analyse_topology(b->faces, b->num_vertices);
    EXPECT_TRUE(t.closed_manifold());
    EXPECT_EQ(t.euler, 2);
    int flips = 0;
    rasterise_uv(*b, 256, &flips);
    EXPECT_EQ(flips, 0);
  }
}

TEST(ProceduralBody, RejectsBadParams) {
  ProceduralBodyParams p;
  p.height = 3.f;
  EXPECT_THROW(make_procedural_body(p), Error);
  p = {};
  p.girth = std::nanf("");
  EXPECT_THROW(make_procedural_body(p), Error);
  p = {};
  p.target_vertices = 10;
  try {
    make_procedural_body(p);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("target_vertices"), std::string::npos);
  }
}

// Marching cubes on analytic fields: a sphere (genus 0) and a torus (genus 1).
TEST(MarchingCubes, SphereAndTorusAreClosedManifolds) {
  for (int shape = 0; shape < 2; ++shape) {
    ScalarGrid g;
    g.nx = g.ny = g.nz = 40;
    g.h = 0.06f;
    for (float& o : g.origin) o = -0.5f * (g.nx - 1) * g.h;
    g.values.resize(size_t(g.nx) * g.ny * g.nz);
    for (int k = 0; k < g.nz; ++k)
      for (int j = 0; j < g.ny; ++j)
        for (int i = 0; i < g.nx; ++i) {
          const float x = g.origin[0] + g.h * i, y = g.origin[1] + g.h * j, z = g.origin[2] + g.h * k;
          const float r = std::sqrt(x * x + y * y);
          g.values[i + g.nx * (j + size_t(g.ny) * k)] =
              shape == 0 ? std::sqrt(x * x + y * y + z * z) - 0.9f : std::sqrt((r - 0.7f) * (r - 0.7f) + z * z) - 0.25f;
        }
    const TriMesh m = marching_cubes(g);
    const MeshTopology t = analyse_topology(m.f, m.num_vertices());
    EXPECT_TRUE(t.closed_manifold()) << "shape " << shape;
    EXPECT_EQ(t.euler, shape == 0 ? 2 : 0) << "shape " << shape;
    EXPECT_GT(signed_volume(m.v, m.f), 0) << "shape " << shape;
    for (int i = 0; i < m.num_vertices(); ++i) {
      const float* p = &m.v[3 * i];
      const float r = std::sqrt(p[0] * p[0] + p[1] * p[1]);
      const float d =
          shape == 0 ? std::sqrt(r * r + p[2] * p[2]) - 0.9f : std::sqrt((r - 0.7f) * (r - 0.7f) + p[2] * p[2]) - 0.25f;
      ASSERT_LT(std::fabs(d), 0.5f * g.h);
    }
  }
}

// Random sign patterns exercise every ambiguous cube configuration; the result must still be closed.
TEST(MarchingCubes, RandomFieldHasNoCracks) {
  ScalarGrid g;
  g.nx = g.ny = g.nz = 14;
  const auto r = test::random_floats(size_t(14) * 14 * 14, 7);
  g.values = r;
  for (int k = 0; k < 14; ++k)
    for (int j = 0; j < 14; ++j)
      for (int i = 0; i < 14; ++i)
        if (i == 0 || j == 0 || k == 0 || i == 13 || j == 13 || k == 13) g.values[i + 14 * (j + 14 * k)] = 1.f;
  const TriMesh m = marching_cubes(g);
  const MeshTopology t = analyse_topology(m.f, m.num_vertices());
  EXPECT_GT(t.num_faces, 1000);
  EXPECT_EQ(t.boundary_edges, 0);
  EXPECT_EQ(t.nonmanifold_edges, 0);
  EXPECT_EQ(t.misoriented_edges, 0);
  EXPECT_EQ(t.nonmanifold_vertices, 0);
  EXPECT_EQ(t.degenerate_faces, 0);
}

TEST(MarchingCubes, RejectsBadGrids) {
  ScalarGrid g;
  g.nx = g.ny = g.nz = 3;
  g.values.resize(10);
  EXPECT_THROW(marching_cubes(g), Error);
  g.nx = 1;
  EXPECT_THROW(marching_cubes(g), Error);
}

// Packed boxes stay inside the square, keep the margin between them, and fill a fair share of it.
TEST(UvPacking, BoxesKeepTheirMarginsInsideTheSquare) {
  const auto r = test::random_floats(60, 3, 0.05f, 1.f);
  std::vector<std::pair<double, double>> boxes;
  for (int i = 0; i < 30; ++i) boxes.emplace_back(r[2 * i], r[2 * i + 1] * (i % 3 == 0 ? 0.2 : 1.0));
  boxes.emplace_back(0.0, 0.0);  // empty chart: skipped
  const double margin = 0.01;
  std::vector<PackedBox> placed;
  const double s = pack_boxes(boxes, margin, placed);
  ASSERT_EQ(placed.size(), boxes.size());
  ASSERT_GT(s, 0);
  double used = 0;
  for (size_t i = 0; i + 1 < boxes.size(); ++i) {
    const double wi = s * (placed[i].turned ? boxes[i].second : boxes[i].first);
    const double hi = s * (placed[i].turned ? boxes[i].first : boxes[i].second);
    used += wi * hi;
    EXPECT_GE(placed[i].x, margin - 1e-12);
    EXPECT_GE(placed[i].y, margin - 1e-12);
    EXPECT_LE(placed[i].x + wi, 1 - margin + 1e-12);
    EXPECT_LE(placed[i].y + hi, 1 - margin + 1e-12);
    for (size_t j = 0; j < i; ++j) {
      const double wj = s * (placed[j].turned ? boxes[j].second : boxes[j].first);
      const double hj = s * (placed[j].turned ? boxes[j].first : boxes[j].second);
      const bool apart =
          placed[i].x >= placed[j].x + wj + margin - 1e-12 || placed[j].x >= placed[i].x + wi + margin - 1e-12 ||
          placed[i].y >= placed[j].y + hj + margin - 1e-12 || placed[j].y >= placed[i].y + hi + margin - 1e-12;
      EXPECT_TRUE(apart) << "boxes " << i << " and " << j;
    }
  }
  EXPECT_GT(used, 0.6);  // random boxes: well over half of the square
  EXPECT_THROW(pack_boxes(boxes, 0.6, placed), Error);
}

TEST(MeshNormals, OctahedronNormalsAreTheAxes) {
  const std::vector<float> v = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
  // One face per octant, counter-clockwise from outside.
  std::vector<int> f;
  for (int sx = 0; sx < 2; ++sx)
    for (int sy = 0; sy < 2; ++sy)
      for (int sz = 0; sz < 2; ++sz) {
        const int a = sx, b = 2 + sy, c = 4 + sz;
        const bool flip = (sx + sy + sz) % 2 == 1;
        f.insert(f.end(), {a, flip ? c : b, flip ? b : c});
      }
  EXPECT_GT(signed_volume(v, f), 0);
  std::vector<float> n;
  compute_vertex_normals(v, f, n);
  ASSERT_EQ(n.size(), v.size());
  for (size_t i = 0; i < v.size(); ++i) EXPECT_NEAR(n[i], v[i], 1e-6f);
  EXPECT_THROW(compute_vertex_normals(v, {0, 1, 99}, n), Error);
  EXPECT_THROW(compute_vertex_normals({0, 0}, {}, n), Error);
}

// A corner tetrahedron stretched along x: faces at the origin have areas 1/2 (yz), 1 (xz), 1 (xy), so
// the area-weighted normal there is -(0.5, 1, 1)/1.5 (a uniform average would give -(1, 1, 1)/sqrt 3).
TEST(MeshNormals, AreaWeighted) {
  const std::vector<float> v = {0, 0, 0, 2, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<int> f = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  EXPECT_GT(signed_volume(v, f), 0);
  std::vector<float> n;
  compute_vertex_normals(v, f, n);
  EXPECT_NEAR(n[0], -0.5f / 1.5f, 1e-6f);
  EXPECT_NEAR(n[1], -1.f / 1.5f, 1e-6f);
  EXPECT_NEAR(n[2], -1.f / 1.5f, 1e-6f);
  // At (2, 0, 0): -z (area 1), -y (area 1) and the slanted face (1, 2, 2)/3 of area 1.5 sum to +x.
  EXPECT_NEAR(n[3], 1.f, 1e-6f);
  EXPECT_NEAR(n[4], 0.f, 1e-6f);
  EXPECT_NEAR(n[5], 0.f, 1e-6f);
}

}  // namespace
}  // namespace skirt::body
