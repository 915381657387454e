// test_capi_mesh.cpp: meshes from oriented points through the C API: options and defaults, the size
// query and accessors, small buffers and NULLs, PLY/OBJ files (and a refused extension), bad input with
// its status and message, and the C++ wrapper's Mesh.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "skirt.h"
#include "skirt.hpp"

namespace fs = std::filesystem;

namespace {

void sphere(int n, float r, std::vector<float>& p, std::vector<float>& q) {
  p.resize(3 * n);
  q.resize(3 * n);
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, rr = std::sqrt(1 - z * z), a = i * 2.399963;
    const float v[3] = {float(rr * std::cos(a)), float(z), float(rr * std::sin(a))};
    for (int k = 0; k < 3; ++k) {
      p[3 * i + k] = r * v[k];
      q[3 * i + k] = v[k];
    }
  }
}

class CapiMesh : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("skirt_capi_mesh_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    sphere(3000, 0.3f, p_, q_);
    ASSERT_EQ(skirt_context_create(nullptr, &ctx_), SKIRT_OK) << skirt_last_error();
  }
  void TearDown() override {
    skirt_context_destroy(ctx_);
    fs::remove_all(dir_);
  }
  fs::path dir_;
  std::vector<float> p_, q_;
  skirt_context* ctx_ = nullptr;
};

TEST_F(CapiMesh, OptionsDefaults) {
  skirt_mesh_options o;
  skirt_mesh_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof(o));
  EXPECT_FLOAT_EQ(o.cell, 0.004f);
  EXPECT_EQ(o.resolution, 0);
  EXPECT_FLOAT_EQ(o.screening, 64.f);
  EXPECT_EQ(o.trim, 0.f);
  skirt_mesh_options_init(nullptr);  // harmless
}

TEST_F(CapiMesh, SphereAccessorsAndFiles) {
  skirt_mesh_options o;
  skirt_mesh_options_init(&o);
  o.cell = 0.02f;
  skirt_mesh* m = nullptr;
  ASSERT_EQ(skirt_points_to_mesh(ctx_, p_.data(), q_.data(), 3000, &o, &m), SKIRT_OK) << skirt_context_last_error(ctx_);
  size_t nv = 0, nf = 0;
  ASSERT_EQ(skirt_mesh_size(m, &nv, &nf), SKIRT_OK);
  EXPECT_GT(nf, 100u);
  EXPECT_EQ(nf, 2 * nv - 4);  // a closed genus-0 triangle mesh: V - E + F = 2 with E = 3F/2
  std::vector<float> v(3 * nv), n(3 * nv);
  std::vector<int32_t> f(3 * nf);
  EXPECT_EQ(skirt_mesh_vertices(m, v.data(), n.data(), v.size() - 1), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_NE(std::string(skirt_last_error()).find("the call needs"), std::string::npos);
  ASSERT_EQ(skirt_mesh_vertices(m, v.data(), n.data(), v.size()), SKIRT_OK);
  EXPECT_EQ(skirt_mesh_faces(m, f.data(), f.size() - 1), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_mesh_faces(m, nullptr, f.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  ASSERT_EQ(skirt_mesh_faces(m, f.data(), f.size()), SKIRT_OK);
  for (size_t i = 0; i < nv; ++i) {
    const float* x = v.data() + 3 * i;
    const float* d = n.data() + 3 * i;
    EXPECT_NEAR(std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]), 0.3f, 0.01f);
    EXPECT_GT(x[0] * d[0] + x[1] * d[1] + x[2] * d[2], 0.f);  // outward
  }
  for (int32_t i : f) ASSERT_TRUE(i >= 0 && size_t(i) < nv);
  const std::string ply = (dir_ / "m.ply").string(), obj = (dir_ / "m.obj").string();
  ASSERT_EQ(skirt_mesh_write(m, ply.c_str()), SKIRT_OK) << skirt_last_error();
  ASSERT_EQ(skirt_mesh_write(m, obj.c_str()), SKIRT_OK) << skirt_last_error();
  size_t count = 0;
  int32_t has = 0;
  ASSERT_EQ(skirt_ply_read(ply.c_str(), nullptr, nullptr, 0, &count, &has), SKIRT_OK);
  EXPECT_EQ(count, nv);
  EXPECT_EQ(has, 1);
  std::ifstream in(obj);
  std::stringstream ss;
  ss << in.rdbuf();
  size_t faces = 0;
  for (size_t pos = 0; (pos = ss.str().find("\nf ", pos)) != std::string::npos; ++pos) ++faces;
  EXPECT_EQ(faces, nf);
  EXPECT_EQ(skirt_mesh_write(m, (dir_ / "m.stl").string().c_str()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_last_error()).find(".ply or .obj"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "m.stl"));
  skirt_mesh_destroy(m);
  skirt_mesh_destroy(nullptr);
}

TEST_F(CapiMesh, BadInput) {
  skirt_mesh* m = reinterpret_cast<skirt_mesh*>(1);
  EXPECT_EQ(skirt_points_to_mesh(ctx_, p_.data(), q_.data(), 3, nullptr, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(m, nullptr);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("at least 4 points"), std::string::npos);
  EXPECT_EQ(skirt_points_to_mesh(ctx_, p_.data(), nullptr, 3000, nullptr, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("no normals"), std::string::npos);
  std::vector<float> bad = p_;
  bad[10] = NAN;
  EXPECT_EQ(skirt_points_to_mesh(ctx_, bad.data(), q_.data(), 3000, nullptr, &m), SKIRT_ERROR_INVALID_VALUE);
  std::vector<float> same(3 * 50, 1.f);
  EXPECT_EQ(skirt_points_to_mesh(ctx_, same.data(), q_.data(), 50, nullptr, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(std::string(skirt_context_last_error(ctx_)).find("all points are equal"), std::string::npos);
  skirt_mesh_options o;
  skirt_mesh_options_init(&o);
  o.struct_size = 4;
  EXPECT_NE(skirt_points_to_mesh(ctx_, p_.data(), q_.data(), 3000, &o, &m), SKIRT_OK);
  EXPECT_EQ(skirt_points_to_mesh(nullptr, p_.data(), q_.data(), 3000, nullptr, &m), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_points_to_mesh(ctx_, p_.data(), q_.data(), 3000, nullptr, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_mesh_size(nullptr, nullptr, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiMesh, Wrapper) {
  skirt::Context ctx;
  skirt::MeshOptions o;
  o.resolution = 30;
  const skirt::Mesh m = skirt::Mesh::from_points(ctx, p_, q_, o);
  const std::vector<float> v = m.vertices(), n = m.normals();
  const std::vector<int32_t> f = m.faces();
  EXPECT_EQ(v.size(), n.size());
  EXPECT_EQ(f.size() / 3, 2 * (v.size() / 3) - 4);
  EXPECT_THROW(skirt::Mesh::from_points(ctx, p_, {}, o), skirt::ApiError);
}

}  // namespace
