// test_io_mesh.cpp: .obj and .ply reading and writing: round trips of every writer and format, hand-made
// files covering the format corners (big-endian, odd property types and orders, polygons, relative
// indices), malformed files rejected with line/element messages, and Debian's assimp-testmodels files
// read with the counts their headers (or an independent text scan) give.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <initializer_list>
#include <sstream>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/obj.hpp"
#include "io/ply.hpp"
#include "test_support.hpp"

namespace skirt::io {
namespace {

using test::expect_error;

namespace fs = std::filesystem;

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = test::temp_dir() + "/" + name;
  write_file_atomic(path, text);
  return path;
}

// ---------------------------------------------------------------- OBJ

TEST(Obj, RoundTripWithAndWithoutAttributes) {
  ObjMesh m;
  m.v = test::random_floats(12, 5);
  m.vt = {0, 0, 1, 0, 1, 1, 0.25f, 0.75f};
  m.vn = {0, 0, 1, 0, 1, 0};
  m.f = {0, 1, 2, 0, 2, 3};
  m.ft = {0, 1, 2, 0, 2, 3};
  m.fn = {0, 0, 0, 1, 1, 1};
  const std::string dir = test::temp_dir();
  write_obj(dir + "/full.obj", m);
  const ObjMesh a = read_obj(dir + "/full.obj");
  EXPECT_EQ(a.v, m.v);  // shortest round-trip float text is exact
  EXPECT_EQ(a.vt, m.vt);
  EXPECT_EQ(a.vn, m.vn);
  EXPECT_EQ(a.f, m.f);
  EXPECT_EQ(a.ft, m.ft);
  EXPECT_EQ(a.fn, m.fn);

  ObjMesh normals_only = m;
  normals_only.vt.clear();
  normals_only.ft.clear();
  write_obj(dir + "/vn.obj", normals_only);
  const ObjMesh b = read_obj(dir + "/vn.obj");
  EXPECT_NE(read_file(dir + "/vn.obj").size(), 0u);
  EXPECT_TRUE(b.ft.empty());
  EXPECT_EQ(b.fn, m.fn);
  const std::vector<unsigned char> text = read_file(dir + "/vn.obj");
  EXPECT_NE(std::string(text.begin(), text.end()).find("f 1//1 2//1 3//1"), std::string::npos);

  ObjMesh plain;
  plain.v = m.v;
  plain.f = m.f;
  write_obj(dir + "/plain.obj", plain);
  const ObjMesh c = read_obj(dir + "/plain.obj");
  EXPECT_EQ(c.f, m.f);
  EXPECT_TRUE(c.ft.empty() && c.fn.empty() && c.vt.empty() && c.vn.empty());
}

TEST(Obj, WriterChecksArrays) {
  ObjMesh m;
  m.v = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  m.f = {0, 1, 3};
  expect_error([&] { write_obj(test::temp_dir() + "/x.obj", m); }, ErrorCode::kInvalidArgument, {"f[2] = 3"});
  m.f = {0, 1, 2};
  m.ft = {0};
  expect_error([&] { write_obj(test::temp_dir() + "/x.obj", m); }, ErrorCode::kInvalidSize, {"ft"});
}

TEST(Obj, PolygonsRelativeIndicesAndCorners) {
  const std::string text =
      "# a quad and a pentagon\n"
      "o thing\nmtllib x.mtl\nusemtl red\ns off\ng g1\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0 1.0\nv 0 1 0 0.5 0.5 0.5\n"  // w and vertex colours dropped
      "v +2 -0 3e-1\n"
      "vt 0 0\nvt 1 0 0\nvt 1 1\nvt 0 1\nvt 0.5\n"
      "vn 0 0 1\n"
      "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
      "f -5/-5/-1 -4/-4/-1 -3/-3/-1 -2/-2/-1 -1/-1/-1\n"
      "l 1 2\np 3\n"
      "f 1/1/1 \\\n 2/2/1 5/5/1\n";  // continued line
  const ObjMesh m = parse_obj(text, "t.obj");
  ASSERT_EQ(m.v.size(), 15u);
  EXPECT_FLOAT_EQ(m.v[12], 2.f);
  EXPECT_FLOAT_EQ(m.v[14], 0.3f);
  ASSERT_EQ(m.vt.size(), 10u);
  EXPECT_FLOAT_EQ(m.vt[8], 0.5f);
  EXPECT_FLOAT_EQ(m.vt[9], 0.f);
  EXPECT_EQ(m.f, (std::vector<int>{0, 1, 2, 0, 2, 3,           // quad fan
                                   0, 1, 2, 0, 2, 3, 0, 3, 4,  // pentagon fan via relative indices
                                   0, 1, 4}));
  EXPECT_EQ(m.ft, m.f);
  EXPECT_EQ(m.fn, std::vector<int>(18, 0));

  const ObjMesh p = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\n", "p.obj");
  EXPECT_TRUE(p.ft.empty());
  EXPECT_EQ(p.fn, (std::vector<int>{0, 0, 0}));
  const ObjMesh q = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1", "q.obj");  // no final newline
  EXPECT_EQ(q.ft, (std::vector<int>{0, 0, 0}));
  EXPECT_TRUE(q.fn.empty());
}

TEST(Obj, FacesWithAndWithoutTextureIndices) {
  // Real files (assimp's regr01.obj) mix textured and untextured faces: corners without get -1.
  const std::string path = test::temp_dir() + "/mixed.obj";
  const ObjMesh m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1 2/1 3/1\nf 1 2//1 3\n", "m.obj");
  EXPECT_EQ(m.ft, (std::vector<int>{0, 0, 0, -1, -1, -1}));
  EXPECT_EQ(m.fn, (std::vector<int>{-1, -1, -1, -1, 0, -1}));
  write_obj(path, m);
  const std::vector<unsigned char> text = read_file(path);
  EXPECT_NE(std::string(text.begin(), text.end()).find("f 1/1 2/1 3/1\nf 1 2//1 3\n"), std::string::npos);
  const ObjMesh back = read_obj(path);
  EXPECT_EQ(back.ft, m.ft);
  EXPECT_EQ(back.fn, m.fn);
}

TEST(Obj, MalformedRejectedWithLine) {
  const std::string v3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_error([&] { parse_obj("v 0 0\n", "m.obj"); }, ErrorCode::kFormat,
               {"m.obj line 1", "'v' needs 3 numbers, found 2"});
  expect_error([&] { parse_obj("# c\nv 1 2 3.1+e2\n", "m.obj"); }, ErrorCode::kFormat,
               {"m.obj line 2", "field 3 of 'v'", "'3.1+e2' is not a number"});
  expect_error([&] { parse_obj(v3 + "f 1 2 4\n", "m.obj"); }, ErrorCode::kFormat,
               {"m.obj line 4", "vertex index 4 out of range (3 defined)"});
  expect_error([&] { parse_obj(v3 + "f 0 1 2\n", "m.obj"); }, ErrorCode::kFormat, {"line 4", "index 0"});
  expect_error([&] { parse_obj(v3 + "f 1 2\n", "m.obj"); }, ErrorCode::kFormat, {"line 4", "at least 3 corners"});
  expect_error([&] { parse_obj(v3 + "f 1 -4 2\n", "m.obj"); }, ErrorCode::kFormat,
               {"line 4", "relative vertex index -4"});
  expect_error([&] { parse_obj(v3 + "vt 0 0\nf 1/1 2/1 3/2\n", "m.obj"); }, ErrorCode::kFormat,
               {"line 5", "texture index 2 out of range (1 defined)"});
  expect_error([&] { parse_obj(v3 + "vn 0 0 1\n\nf 1//1 2//1 3//1\nf 1//1 2//-2 3//1\n", "m.obj"); },
               ErrorCode::kFormat, {"line 7", "relative normal index -2"});
  expect_error([&] { parse_obj(v3 + "f 1/x 2 3\n", "m.obj"); }, ErrorCode::kFormat,
               {"line 4", "bad texture index 'x'"});
  expect_error([&] { parse_obj(v3 + "f 1//1/ 2 3\n", "m.obj"); }, ErrorCode::kFormat, {"line 4"});
  expect_error([] { read_obj("/nonexistent/skirt/m.obj"); }, ErrorCode::kIo, {"/nonexistent/skirt/m.obj"});
}

TEST(Obj, AssimpTestModels) {
  const std::string dir = "/usr/share/assimp/models/OBJ";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " absent (Debian package assimp-testmodels)";
  // Counts from `grep -c '^v '` and the fan sum of `f` records (awk '{t += NF - 3}').
  struct Known {
    const char* file;
    size_t v, tris;
    bool vt, vn;
  };
  const Known known[] = {{"box.obj", 8, 12, false, false},
                         {"spider.obj", 762, 1368, true, true},
                         {"WusonOBJ.obj", 2117, 3732, true, true}};
  for (const Known& k : known) {
    const ObjMesh m = read_obj(dir + "/" + k.file);
    EXPECT_EQ(m.v.size() / 3, k.v) << k.file;
    EXPECT_EQ(m.f.size() / 3, k.tris) << k.file;
    EXPECT_EQ(!m.ft.empty(), k.vt) << k.file;
    EXPECT_EQ(!m.fn.empty(), k.vn) << k.file;
  }
  const ObjMesh r = read_obj(dir + "/regr01.obj");  // mixes textured and untextured faces
  EXPECT_EQ(r.f.size() / 3, 2710u);
  EXPECT_TRUE(std::count(r.ft.begin(), r.ft.end(), -1) > 0 && std::count(r.ft.begin(), r.ft.end(), 0) > 0);
  // Every file either reads or fails with a skirt::Error; number_formats.obj holds "3.1+e2", not a number.
  int read = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".obj") continue;
    try {
      read_obj(entry.path().string());
      ++read;
    } catch (const Error& e) {
      EXPECT_EQ(entry.path().filename(), "number_formats.obj") << e.what();
    }
  }
  EXPECT_GE(read, 15);
}

// ---------------------------------------------------------------- PLY

PlyData sample_ply(bool normals, bool colors, bool faces) {
  PlyData d;
  d.positions = test::random_floats(3 * 7, 11, -2.f, 2.f);
  if (normals) d.normals = test::random_floats(3 * 7, 12);
  if (colors) d.colors = normal_colors(test::random_floats(3 * 7, 13));
  if (faces) d.faces = {0, 1, 2, 2, 3, 4, 4, 5, 6, 6, 0, 3};
  return d;
}

TEST(Ply, RoundTripEveryFormat) {
  for (PlyFormat fmt : {PlyFormat::kAscii, PlyFormat::kBinaryLE, PlyFormat::kBinaryBE}) {
    for (int variant = 0; variant < 3; ++variant) {
      const PlyData d = sample_ply(variant >= 1, variant == 2, variant != 1);
      const std::string path = test::temp_dir() + "/r.ply";
      write_ply(path, d, fmt);
      const PlyData r = read_ply(path);
      EXPECT_EQ(r.positions, d.positions) << static_cast<int>(fmt) << " " << variant;
      EXPECT_EQ(r.normals, d.normals);
      EXPECT_EQ(r.colors, d.colors);
      EXPECT_EQ(r.faces, d.faces);
    }
  }
  // The default format is binary little-endian.
  const std::string path = test::temp_dir() + "/d.ply";
  write_ply(path, sample_ply(true, false, false));
  const std::vector<unsigned char> b = read_file(path);
  EXPECT_NE(std::string(b.begin(), b.begin() + 60).find("format binary_little_endian 1.0"), std::string::npos);
}

TEST(Ply, WriterChecksArrays) {
  PlyData d = sample_ply(true, true, true);
  d.normals.pop_back();
  expect_error([&] { write_ply(test::temp_dir() + "/x.ply", d); }, ErrorCode::kInvalidSize, {"normals"});
  d = sample_ply(false, false, true);
  d.faces[4] = 7;
  expect_error([&] { write_ply(test::temp_dir() + "/x.ply", d); }, ErrorCode::kInvalidArgument, {"faces[4] = 7"});
}

TEST(Ply, NormalColoursMatchSkirtReference) {
  EXPECT_EQ(normal_colors({1, 0, -1}), (std::vector<unsigned char>{255, 128, 0}));
  // SkiRT's customized_export_ply: uint8(n * 127.5 + 128) after clipping, i.e. the same mapping.
  const std::vector<float> n = test::random_floats(3000, 21);
  const std::vector<unsigned char> c = normal_colors(n);
  for (size_t i = 0; i < n.size(); ++i) {
    ASSERT_EQ(c[i], static_cast<unsigned char>(std::floor(n[i] * 127.5f + 128.f))) << n[i];
  }
  expect_error([] { normal_colors({1, 2}); }, ErrorCode::kInvalidSize, {"multiple of 3"});
}

// Big-endian bytes of a value.
template <class T>
void put_be(std::string& s, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__) std::reverse(b, b + sizeof(T));
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

TEST(Ply, HandMadeBigEndianOddTypes) {
  // Normals first, double positions, short extras, ushort colours are clamped, a material element in the
  // middle, and faces with an int8 count and ushort indices (a triangle and a quad).
  std::string s =
      "ply\r\nformat binary_big_endian 1.0\r\ncomment hand made\r\nelement vertex 4\r\n"
      "property float nz\r\nproperty float ny\r\nproperty float nx\r\nproperty double x\r\nproperty short extra\r\n"
      "property double y\r\nproperty double z\r\nproperty uchar red\r\nproperty uchar green\r\nproperty uchar blue\r\n"
      "property list uchar int stuff\r\n"
      "element material 1\r\nproperty ushort id\r\n"
      "element face 2\r\nproperty list char ushort vertex_indices\r\nproperty float quality\r\nend_header\r\n";
  for (int i = 0; i < 4; ++i) {
    put_be<float>(s, 0.5f);          // nz
    put_be<float>(s, -1.f * i);      // ny
    put_be<float>(s, 0.25f);         // nx
    put_be<double>(s, 1.0 + i);      // x
    put_be<int16_t>(s, -7);          // extra
    put_be<double>(s, 2.0 * i);      // y
    put_be<double>(s, -3.5);         // z
    s += static_cast<char>(10 * i);  // rgb
    s += static_cast<char>(200);
    s += static_cast<char>(255);
    s += static_cast<char>(2);  // a list of two ints, ignored
    put_be<int32_t>(s, 99);
    put_be<int32_t>(s, 98);
  }
  put_be<uint16_t>(s, 5);  // material id
  s += static_cast<char>(3);
  for (uint16_t i : {0, 1, 2}) put_be<uint16_t>(s, i);
  put_be<float>(s, 1.f);
  s += static_cast<char>(4);
  for (uint16_t i : {0, 1, 2, 3}) put_be<uint16_t>(s, i);
  put_be<float>(s, 1.f);
  const PlyData d = read_ply(write_text("be.ply", s));
  ASSERT_EQ(d.num_points(), 4u);
  EXPECT_EQ(d.positions, (std::vector<float>{1, 0, -3.5f, 2, 2, -3.5f, 3, 4, -3.5f, 4, 6, -3.5f}));
  EXPECT_EQ(d.normals, (std::vector<float>{0.25f, 0, 0.5f, 0.25f, -1, 0.5f, 0.25f, -2, 0.5f, 0.25f, -3, 0.5f}));
  EXPECT_EQ(d.colors, (std::vector<unsigned char>{0, 200, 255, 10, 200, 255, 20, 200, 255, 30, 200, 255}));
  EXPECT_EQ(d.faces, (std::vector<int>{0, 1, 2, 0, 1, 2, 0, 2, 3}));
}

TEST(Ply, HandMadeAsciiVariants) {
  // int8/uint8/int32 spellings, float colours in [0, 1], a polygon, a 2-corner face dropped, tabs.
  const std::string s =
      "ply\nformat ascii 1.0\nobj_info made by hand\nelement vertex 4\nproperty float32 x\nproperty float32 y\n"
      "property float32 z\nproperty float r\nproperty float g\nproperty float b\n"
      "element face 3\nproperty list uint8 int32 vertex_index\nend_header\n"
      "0 0 0 1 0 0.5\n1\t0 0 0 1 0\n\n1 1 0 0 0 1\n0 1 0 0.2 0.4 0.6\n"
      "4 0 1 2 3\n2 0 1\n3 3 2 1\n";
  const PlyData d = read_ply(write_text("a.ply", s));
  ASSERT_EQ(d.num_points(), 4u);
  EXPECT_TRUE(d.normals.empty());
  EXPECT_EQ(d.colors, (std::vector<unsigned char>{255, 0, 128, 0, 255, 0, 0, 0, 255, 51, 102, 153}));
  EXPECT_EQ(d.faces, (std::vector<int>{0, 1, 2, 0, 2, 3, 3, 2, 1}));
}

TEST(Ply, MalformedRejected) {
  const std::string head =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nend_header\n";
  expect_error([&] { read_ply(write_text("frame_0012.ply", head + "0 0 0 0 0 1\n1 2 3\n")); }, ErrorCode::kFormat,
               {"frame_0012.ply line 12: expected 6 properties, found 3"});
  expect_error([&] { read_ply(write_text("f.ply", head + "0 0 0 0 0 1\n")); }, ErrorCode::kFormat,
               {"f.ply", "element 'vertex' declares 2 entries, file ends after 1"});
  expect_error([&] { read_ply(write_text("f.ply", head + "0 0 0 0 0 1\n0 0 0 0 0 z\n")); }, ErrorCode::kFormat,
               {"line 12", "property 'nz'", "'z' is not a number"});
  expect_error([&] { read_ply(write_text("f.ply", head + "0 0 0 0 0 1\n0 0 0 0 0 1\n7\n")); }, ErrorCode::kFormat,
               {"line 13", "data after the last declared element"});
  expect_error([&] { read_ply(write_text("f.ply", "plx\n" + head.substr(4))); }, ErrorCode::kFormat,
               {"f.ply", "not a PLY file"});
  expect_error([&] { read_ply(write_text("f.ply", head.substr(0, head.size() - 11))); }, ErrorCode::kFormat,
               {"no end_header"});
  expect_error([&] { read_ply(write_text("f.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\n")); },
               ErrorCode::kFormat, {"f.ply line 4", "unknown property type 'float16'"});
  expect_error([&] { read_ply(write_text("f.ply", "ply\nformat ascii 2.0\n")); }, ErrorCode::kFormat,
               {"line 2", "unsupported PLY version"});
  expect_error([&] { read_ply(write_text("f.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n")); },
               ErrorCode::kFormat, {"line 3", "property before any element"});
  expect_error(
      [&] {
        read_ply(write_text("f.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n0\n"));
      },
      ErrorCode::kFormat, {"lacks x, y or z"});
  expect_error([&] { read_ply(write_text("f.ply", "ply\nelement vertex 0\nend_header\n")); }, ErrorCode::kFormat,
               {"no format line"});

  const std::string faces =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
  expect_error([&] { read_ply(write_text("f.ply", faces + "3 0 1 5\n")); }, ErrorCode::kFormat,
               {"line 13", "vertex index 5 out of range (3 vertices)"});
  expect_error([&] { read_ply(write_text("f.ply", faces + "4 0 1 2\n")); }, ErrorCode::kFormat,
               {"line 13", "list 'vertex_indices' declares 4 values, found 3"});
  expect_error([&] { read_ply(write_text("f.ply", faces + "3 0 1 2 9\n")); }, ErrorCode::kFormat,
               {"line 13", "1 extra values"});

  // Binary: cut inside vertex 12 of 20.
  PlyData d;
  d.positions = test::random_floats(60, 3);
  const std::string path = test::temp_dir() + "/frame.ply";
  write_ply(path, d, PlyFormat::kBinaryLE);
  std::vector<unsigned char> b = read_file(path);
  b.resize(b.size() - 8 * 12 + 4);
  write_file_atomic(path, b.data(), b.size());
  expect_error([&] { read_ply(path); }, ErrorCode::kFormat, {"frame.ply: vertex 12: file ends early (binary)"});
  // Binary face list whose count runs past the end.
  std::string bf =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  bf.append(12, '\0');
  bf += static_cast<char>(200);
  bf.append(8, '\0');
  expect_error([&] { read_ply(write_text("bf.ply", bf)); }, ErrorCode::kFormat, {"face 0: file ends early (binary)"});
  expect_error([] { read_ply("/nonexistent/skirt/f.ply"); }, ErrorCode::kIo, {"/nonexistent/skirt/f.ply"});
}

// Every prefix and many single-byte corruptions of each format either read or throw skirt::Error.
TEST(Ply, DamagedBytesNeverCrash) {
  for (PlyFormat fmt : {PlyFormat::kAscii, PlyFormat::kBinaryLE, PlyFormat::kBinaryBE}) {
    const std::string path = test::temp_dir() + "/d.ply";
    write_ply(path, sample_ply(true, true, true), fmt);
    const std::vector<unsigned char> bytes = read_file(path);
    int errors = 0;
    auto attempt = [&](const std::vector<unsigned char>& b) {
      try {
        parse_ply(b.data(), b.size(), "d.ply");
      } catch (const Error&) {
        ++errors;
      }
    };
    for (size_t n = 0; n < bytes.size(); ++n) attempt(std::vector<unsigned char>(bytes.begin(), bytes.begin() + n));
    // Every strict prefix misses data, except the ascii file without its final '\n'.
    EXPECT_EQ(errors, static_cast<int>(bytes.size()) - (fmt == PlyFormat::kAscii ? 1 : 0)) << static_cast<int>(fmt);
    for (size_t i = 0; i < bytes.size(); ++i) {
      for (unsigned char v : {'\0', '\xff', ' ', '\n', '9', '-'}) {
        std::vector<unsigned char> b = bytes;
        b[i] = v;
        attempt(b);
      }
    }
  }
}

TEST(Obj, DamagedTextNeverCrashes) {
  ObjMesh m;
  m.v = test::random_floats(15, 4);
  m.vt = test::random_floats(10, 5);
  m.vn = test::random_floats(15, 6);
  m.f = {0, 1, 2, 2, 3, 4};
  m.ft = m.f;
  m.fn = m.f;
  const std::string path = test::temp_dir() + "/d.obj";
  write_obj(path, m);
  const std::vector<unsigned char> b = read_file(path);
  const std::string text(b.begin(), b.end());
  for (size_t i = 0; i < text.size(); ++i) {
    for (char v : {'\0', '/', '-', ' ', '\n', 'f', '0'}) {
      std::string t = text;
      t[i] = v;
      try {
        parse_obj(t, "d.obj");
      } catch (const Error&) {
      }
      try {
        parse_obj(text.substr(0, i), "d.obj");
      } catch (const Error&) {
      }
    }
  }
}

// Independent header scan: the declared count of an element, or 0.
size_t declared(const std::string& path, const std::string& element) {
  const std::vector<unsigned char> b = read_file(path);
  std::istringstream in(std::string(b.begin(), b.end()));
  std::string line;
  while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
    std::istringstream ls(line);
    std::string kw, name;
    size_t n = 0;
    if (ls >> kw >> name >> n && kw == "element" && name == element) return n;
  }
  return 0;
}

TEST(Ply, AssimpTestModels) {
  const std::string dir = "/usr/share/assimp/models/PLY";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " absent (Debian package assimp-testmodels)";
  // Triangles after fan triangulation, from an awk sum of (count - 2) over the ascii face lines and, for
  // cube_binary.ply, its 12 face records of 3 indices each (xxd). pond.0.ply is cut short: its header ends
  // at byte 276 and declares 70051 vertices of 31 bytes, but only 2171512 bytes (70048.77 vertices) follow.
  const std::pair<const char*, size_t> tris[] = {{"Wuson.ply", 3732}, {"cube.ply", 12},       {"cube_binary.ply", 12},
                                                 {"cube_uv.ply", 12}, {"float-color.ply", 1}, {"issue623.ply", 0},
                                                 {"points.ply", 0},   {"pond.0.ply", 0}};
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".ply") continue;
    const std::string path = entry.path().string(), name = entry.path().filename().string();
    SCOPED_TRACE(name);
    if (name == "pond.0.ply") {
      expect_error([&] { read_ply(path); }, ErrorCode::kFormat, {"pond.0.ply: vertex 70048: file ends early (binary)"});
      continue;
    }
    const PlyData d = read_ply(path);
    ++files;
    EXPECT_EQ(d.num_points(), declared(path, "vertex"));
    bool known = false;
    for (const auto& [file, t] : tris) {
      if (name == file) {
        EXPECT_EQ(d.faces.size() / 3, t);
        known = true;
      }
    }
    if (!known) {
      EXPECT_GE(d.faces.size() / 3, declared(path, "face"));
    }
  }
  EXPECT_GE(files, 1);
  if (!fs::exists(dir + "/points.ply")) return;
  // Spot values: points.ply (uchar colours after positions, normals last), float-color.ply (float rgb).
  const PlyData p = read_ply(dir + "/points.ply");
  EXPECT_EQ(p.colors.size(), 12u);
  EXPECT_EQ(p.normals.size(), 12u);
  const PlyData f = read_ply(dir + "/float-color.ply");
  EXPECT_EQ(f.colors, (std::vector<unsigned char>{0, 0, 255, 0, 0, 255, 0, 0, 255}));
  EXPECT_FLOAT_EQ(f.positions[6], 200.f);
  const PlyData w = read_ply(dir + "/Wuson.ply");  // its header holds a bare "Created by Blender3D" line
  EXPECT_EQ(w.normals.size(), w.positions.size());
  EXPECT_TRUE(w.colors.empty());
}

}  // namespace
}  // namespace skirt::io
