// test_capi_points.cpp: rendering to RGBA buffers and PNG files, and PLY reading/writing through the C
// API (options, NULLs, small buffers, unwritable paths, malformed files).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "skirt.h"

namespace fs = std::filesystem;

namespace {

// A unit sphere of n points with outward normals.
void sphere(int n, std::vector<float>& p, std::vector<float>& q) {
  p.resize(3 * n);
  q.resize(3 * n);
  for (int i = 0; i < n; ++i) {
    const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), a = i * 2.399963;
    const float v[3] = {float(r * std::cos(a)), float(z), float(r * std::sin(a))};
    for (int k = 0; k < 3; ++k) p[3 * i + k] = q[3 * i + k] = v[k];
  }
}

class CapiPoints : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("skirt_capi_points_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    sphere(2000, p_, q_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  std::vector<float> p_, q_;
};

}  // namespace

TEST_F(CapiPoints, RenderToRgba) {
  skirt_render_options_init(nullptr);
  skirt_render_options o;
  skirt_render_options_init(&o);
  EXPECT_EQ(o.struct_size, sizeof o);
  EXPECT_EQ(o.width, 512);
  EXPECT_EQ(o.height, 512);
  o.width = 64, o.height = 40;
  std::vector<uint8_t> img(64 * 40 * 4), lit(img.size());
  ASSERT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, &o, img.data(), img.size()), SKIRT_OK)
      << skirt_last_error();
  // The sphere covers the middle of the frame, not the corner.
  const uint8_t* corner = &img[0];
  const uint8_t* centre = &img[(20 * 64 + 32) * 4];
  EXPECT_NE(std::memcmp(corner, centre, 3), 0);
  o.lambert = 1;
  o.yaw_degrees = 45;
  ASSERT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, &o, lit.data(), lit.size()), SKIRT_OK);
  EXPECT_NE(img, lit);
  ASSERT_EQ(skirt_render_points(p_.data(), nullptr, 2000, &o, lit.data(), lit.size()), SKIRT_OK);  // no normals
  ASSERT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, nullptr, nullptr, 0), SKIRT_ERROR_INVALID_ARGUMENT);
  std::vector<uint8_t> big(512 * 512 * 4);
  ASSERT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, nullptr, big.data(), big.size()), SKIRT_OK);  // defaults

  EXPECT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, &o, img.data(), img.size() - 1), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_render_points(nullptr, q_.data(), 2000, &o, img.data(), img.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_render_points(p_.data(), q_.data(), 0, &o, img.data(), img.size()), SKIRT_ERROR_INVALID_SIZE);
  o.width = 4;
  EXPECT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, &o, img.data(), img.size()), SKIRT_ERROR_INVALID_ARGUMENT);
  skirt_render_options_init(&o);
  o.struct_size = 4;
  EXPECT_EQ(skirt_render_points(p_.data(), q_.data(), 2000, &o, big.data(), big.size()), SKIRT_ERROR_INVALID_ARGUMENT);
}

TEST_F(CapiPoints, RenderToPng) {
  skirt_render_options o;
  skirt_render_options_init(&o);
  o.width = o.height = 32;
  const std::string path = (dir_ / "a.png").string();
  ASSERT_EQ(skirt_render_png(p_.data(), q_.data(), 2000, &o, path.c_str()), SKIRT_OK) << skirt_last_error();
  std::ifstream f(path, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  EXPECT_EQ(std::memcmp(sig, "\x89PNG\r\n\x1a\n", 8), 0);
  EXPECT_EQ(skirt_render_png(p_.data(), q_.data(), 2000, &o, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_render_png(nullptr, q_.data(), 2000, &o, path.c_str()), SKIRT_ERROR_INVALID_ARGUMENT);
  const std::string unwritable = (dir_ / "no" / "dir" / "a.png").string();
  EXPECT_EQ(skirt_render_png(p_.data(), q_.data(), 2000, &o, unwritable.c_str()), SKIRT_ERROR_IO);
}

TEST_F(CapiPoints, PlyWriteReadRoundTrip) {
  const std::string path = (dir_ / "a.ply").string();
  ASSERT_EQ(skirt_ply_write(path.c_str(), p_.data(), q_.data(), 2000), SKIRT_OK) << skirt_last_error();
  size_t n = 0;
  int32_t has = -1;
  ASSERT_EQ(skirt_ply_read(path.c_str(), nullptr, nullptr, 0, &n, &has), SKIRT_OK) << skirt_last_error();
  EXPECT_EQ(n, 2000u);
  EXPECT_EQ(has, 1);
  std::vector<float> p(3 * n), q(3 * n);
  ASSERT_EQ(skirt_ply_read(path.c_str(), p.data(), q.data(), p.size(), &n, nullptr), SKIRT_OK);
  EXPECT_EQ(p, p_);
  for (size_t i = 0; i < q.size(); ++i) ASSERT_NEAR(q[i], q_[i], 1e-6);
  EXPECT_EQ(skirt_ply_read(path.c_str(), p.data(), q.data(), p.size() - 1, &n, nullptr), SKIRT_ERROR_INVALID_SIZE);
  EXPECT_EQ(skirt_ply_read(path.c_str(), p.data(), nullptr, p.size(), nullptr, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_ply_read(nullptr, nullptr, nullptr, 0, &n, nullptr), SKIRT_ERROR_INVALID_ARGUMENT);

  // Without normals: has_normals 0 and a zero-filled normal buffer.
  const std::string bare = (dir_ / "bare.ply").string();
  ASSERT_EQ(skirt_ply_write(bare.c_str(), p_.data(), nullptr, 10), SKIRT_OK);
  std::vector<float> bp(30), bq(30, 5.f);
  ASSERT_EQ(skirt_ply_read(bare.c_str(), bp.data(), bq.data(), bp.size(), &n, &has), SKIRT_OK);
  EXPECT_EQ(n, 10u);
  EXPECT_EQ(has, 0);
  for (float v : bq) EXPECT_EQ(v, 0.f);

  EXPECT_EQ(skirt_ply_write(nullptr, p_.data(), nullptr, 10), SKIRT_ERROR_INVALID_ARGUMENT);
  EXPECT_EQ(skirt_ply_write(bare.c_str(), nullptr, nullptr, 10), SKIRT_ERROR_INVALID_ARGUMENT);
  const std::string unwritable = (dir_ / "no" / "dir" / "a.ply").string();
  EXPECT_EQ(skirt_ply_write(unwritable.c_str(), p_.data(), nullptr, 10), SKIRT_ERROR_IO);
}

TEST_F(CapiPoints, MalformedPly) {
  size_t n = 0;
  const std::string missing = (dir_ / "missing.ply").string();
  EXPECT_EQ(skirt_ply_read(missing.c_str(), nullptr, nullptr, 0, &n, nullptr), SKIRT_ERROR_IO);
  const std::string ascii = (dir_ / "ascii.ply").string();
  std::ofstream(ascii) << "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                          "property float z\nend_header\n0 0 0\n1 2 3\n";
  ASSERT_EQ(skirt_ply_read(ascii.c_str(), nullptr, nullptr, 0, &n, nullptr), SKIRT_OK) << skirt_last_error();
  EXPECT_EQ(n, 2u);
  const std::string shortp = (dir_ / "short.ply").string();
  std::ofstream(shortp) << "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                           "property float z\nend_header\n0 0 0\n1 2\n";
  EXPECT_EQ(skirt_ply_read(shortp.c_str(), nullptr, nullptr, 0, &n, nullptr), SKIRT_ERROR_FORMAT);
  const std::string junk = (dir_ / "junk.ply").string();
  std::ofstream(junk) << "not a ply file\n";
  EXPECT_EQ(skirt_ply_read(junk.c_str(), nullptr, nullptr, 0, &n, nullptr), SKIRT_ERROR_FORMAT);
  EXPECT_NE(std::string(skirt_last_error()).find("junk.ply"), std::string::npos) << skirt_last_error();
}
