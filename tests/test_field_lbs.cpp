// test_field_lbs.cpp: LbsField end to end: build, the file cache keyed by the inputs (hit, miss on a
// changed setting, damaged files refused and rebuilt), save/load, and device queries against the host.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "field/field_file.hpp"
#include "field/lbs_field.hpp"
#include "runtime/buffer.hpp"
#include "runtime/runtime.hpp"
#include "test_field_support.hpp"
#include "test_support.hpp"

namespace skirt::field {
namespace {

FieldConfig small_config(const std::string& cache_dir) {
  FieldConfig c;
  c.grid.lo = {-0.4f, -1.f, -0.3f};
  c.grid.hi = {0.4f, 0.3f, 0.3f};
  c.grid.n = {21, 34, 11};
  c.cache_dir = cache_dir;
  return c;
}

TEST(FieldLbs, CachesByInputsAndRefusesDamagedFiles) {
  Runtime& rt = test::runtime();
  const body::BodyModel body = test::two_leg_body();
  const std::string dir = test::temp_dir();
  const FieldConfig cfg = small_config(dir);
  FieldBuildReport r1, r2, r3, r4;
  const LbsField a = LbsField::build(rt, body, cfg, &r1);
  EXPECT_FALSE(r1.from_cache);
  ASSERT_FALSE(r1.cache_path.empty());
  EXPECT_TRUE(std::filesystem::exists(r1.cache_path));
  EXPECT_GT(r1.smoother.levels.size(), 0u);

  const LbsField b = LbsField::build(rt, body, cfg, &r2);
  EXPECT_TRUE(r2.from_cache);
  EXPECT_EQ(a.weights(), b.weights());
  EXPECT_EQ(a.key(), b.key());

  // A different smoother setting is a different key, hence a different file.
  FieldConfig other = cfg;
  other.smoother.fidelity = 0.2f;
  EXPECT_NE(LbsField::cache_key(body, other), a.key());
  body::BodyModel moved = body;
  moved.vertices[0] += 1e-3f;
  EXPECT_NE(LbsField::cache_key(moved, cfg), a.key());
  FieldConfig report_only = cfg;
  report_only.smoother.energy_every = 3;
  EXPECT_EQ(LbsField::cache_key(body, report_only), a.key());

  // Flip one payload byte: the CRC check refuses the file and build() recomputes (and rewrites it).
  std::vector<unsigned char> bytes = read_file(r1.cache_path);
  bytes[bytes.size() / 2] ^= 0x40;
  write_file_atomic(r1.cache_path, bytes.data(), bytes.size());
  try {
    LbsField::load(r1.cache_path);
    FAIL() << "a damaged file must not load";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("CRC"), std::string::npos) << e.what();
  }
  const LbsField c = LbsField::build(rt, body, cfg, &r3);
  EXPECT_FALSE(r3.from_cache);
  EXPECT_NE(r3.cache_note.find("CRC"), std::string::npos) << r3.cache_note;
  EXPECT_EQ(c.weights(), a.weights());
  const LbsField d = LbsField::build(rt, body, cfg, &r4);
  EXPECT_TRUE(r4.from_cache);

  FieldConfig off = cfg;
  off.cache_dir = "off";
  FieldBuildReport r5;
  LbsField::build(rt, body, off, &r5);
  EXPECT_TRUE(r5.cache_path.empty());
  EXPECT_FALSE(r5.from_cache);
}

TEST(FieldLbs, FileFormatErrorsAreNamed) {
  FieldFile f;
  f.grid.n = {3, 4, 5};
  f.num_joints = 2;
  f.key = std::string(64, 'a');
  f.weights = test::random_floats(f.grid.voxels() * 2, 1, 0.f, 1.f);
  const std::string path = test::temp_dir() + "/f.bin";
  write_field_file(path, f);
  const FieldFile g = read_field_file(path);
  EXPECT_EQ(g.weights, f.weights);
  EXPECT_EQ(g.key, f.key);
  EXPECT_EQ(g.grid.n, f.grid.n);

  std::vector<unsigned char> bytes = read_file(path);
  auto expect = [&](std::vector<unsigned char> b, ErrorCode code, const char* what) {
    write_file_atomic(path, b.data(), b.size());
    try {
      read_field_file(path);
      FAIL() << what;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  expect(std::vector<unsigned char>(bytes.begin(), bytes.begin() + 100), ErrorCode::kFormat, "short header");
  expect(std::vector<unsigned char>(bytes.begin(), bytes.end() - 4), ErrorCode::kFormat, "truncated payload");
  std::vector<unsigned char> magic = bytes;
  magic[0] = 'X';
  expect(magic, ErrorCode::kFormat, "bad magic");
  std::vector<unsigned char> newer = bytes;
  const uint32_t v = 99;
  std::memcpy(newer.data() + 8, &v, 4);
  expect(newer, ErrorCode::kVersion, "newer version");
  std::vector<unsigned char> v1(128, 0);  // the format before the shared container: refused, named
  std::memcpy(v1.data(), "SKRTFLD", 8);
  v1[8] = 1;
  write_file_atomic(path, v1.data(), v1.size());
  try {
    read_field_file(path);
    ADD_FAILURE() << "format 1 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("format version 1 is older"), std::string::npos) << e.what();
  }
  std::vector<unsigned char> flipped = bytes;  // one weight bit: the section CRC catches it
  flipped[flipped.size() - 10] ^= 4;
  expect(flipped, ErrorCode::kFormat, "damaged weights");
  EXPECT_THROW(read_field_file(test::temp_dir() + "/missing.bin"), Error);
}

TEST(FieldLbs, SaveLoadAndDeviceQueryMatchHost) {
  Runtime& rt = test::runtime();
  const LbsField f = LbsField::build(rt, test::two_leg_body(), small_config("off"));
  const std::string path = test::temp_dir() + "/field.bin";
  f.save(path);
  const LbsField g = LbsField::load(path);
  EXPECT_EQ(g.weights(), f.weights());
  EXPECT_EQ(g.num_joints(), 3);

  const int n = 300, n_pad = 384, J = g.num_joints();
  std::vector<float> p = test::random_floats(3 * n_pad, 4, -0.5f, 0.5f);
  for (int i = 0; i < n_pad; ++i) p[n_pad + i] = -0.45f + 0.8f * p[n_pad + i];  // y around the legs
  std::vector<float> host(J * n_pad, 0.f);
  g.query_host(p.data(), n, n_pad, host.data());
  Buffer pb = Buffer::from(rt, p), ob = Buffer::from(rt, std::vector<float>(J * n_pad, 0.f));
  g.query(rt, pb.mem(), n, n_pad, ob.mem());
  const std::vector<float> dev = ob.to_vector(rt);
  for (int i = 0; i < n; ++i) {
    float sum = 0.f;
    for (int j = 0; j < J; ++j) {
      ASSERT_NEAR(dev[j * n_pad + i], host[j * n_pad + i], 2e-6f);
      EXPECT_GE(dev[j * n_pad + i], 0.f);
      sum += dev[j * n_pad + i];
    }
    EXPECT_NEAR(sum, 1.f, 1e-5f);
  }
  LbsField empty;
  EXPECT_THROW(empty.query_host(p.data(), n, n_pad, host.data()), Error);
}

}  // namespace
}  // namespace skirt::field
