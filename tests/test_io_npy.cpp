// test_io_npy.cpp: .npy/.npz reading and writing: round trips of every writer, hand-built NumPy bytes
// (both byte orders, C and Fortran order, format versions 1-3), zip64 and Python-zipfile interop, and
// malformed files rejected with the promised messages. No Python or NumPy is needed.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <initializer_list>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/npy.hpp"
#include "io/zip.hpp"
#include "test_support.hpp"

namespace skirt::io {
namespace {

using test::expect_error;

using Bytes = std::vector<unsigned char>;

// A .npy blob built from a literal header dictionary, independent of serialize_npy.
Bytes npy_bytes(const std::string& dict, const Bytes& raw, int major = 1) {
  std::string d = dict;
  const size_t prefix = major == 1 ? 10 : 12;
  d.append((64 - (prefix + d.size() + 1) % 64) % 64, ' ');
  d += '\n';
  Bytes out = {0x93, 'N', 'U', 'M', 'P', 'Y', static_cast<unsigned char>(major), 0};
  const uint32_t len = static_cast<uint32_t>(d.size());
  out.push_back(len & 0xff);
  out.push_back((len >> 8) & 0xff);
  if (major != 1) {
    out.push_back((len >> 16) & 0xff);
    out.push_back(len >> 24);
  }
  out.insert(out.end(), d.begin(), d.end());
  out.insert(out.end(), raw.begin(), raw.end());
  return out;
}

// Element bytes in an explicit byte order, whatever the host's.
template <class T>
Bytes pack(std::initializer_list<T> values, bool big_endian) {
  Bytes out;
  for (T v : values) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    const bool host_le = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
    if (big_endian == host_le) std::reverse(b, b + sizeof(T));
    out.insert(out.end(), b, b + sizeof(T));
  }
  return out;
}

NpyArray parse(const Bytes& b) { return parse_npy(b.data(), b.size(), "test.npy"); }

void write_bytes(const std::string& path, const Bytes& b) { write_file_atomic(path, b.data(), b.size()); }

TEST(Npy, Float32RoundTrip) {
  const std::string path = test::temp_dir() + "/a.npy";
  const std::vector<float> v = test::random_floats(12, 1);
  write_npy(path, make_npy(v, {3, 4}));
  const NpyArray a = read_npy(path);
  EXPECT_EQ(a.kind, 'f');
  EXPECT_EQ(a.itemsize, 4);
  EXPECT_EQ(a.shape, (std::vector<size_t>{3, 4}));
  EXPECT_FALSE(a.fortran_order);
  EXPECT_EQ(a.to_float(), v);
  // Header: magic, version 1.0, a dictionary padded so the data starts on a 64-byte boundary.
  const Bytes raw = read_file(path);
  const size_t hlen = raw[8] | (raw[9] << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_EQ(raw[10 + hlen - 1], '\n');
  EXPECT_EQ(std::string(raw.begin() + 10, raw.begin() + 69),
            "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }");
}

TEST(Npy, OtherDtypesRoundTrip) {
  const std::string dir = test::temp_dir();
  const std::vector<double> d = {1.5, -2.25, 1e300, 0.1};
  write_npy(dir + "/d.npy", make_npy(d, {4}));
  const NpyArray ad = read_npy(dir + "/d.npy");
  EXPECT_EQ(ad.descr(), "<f8");
  EXPECT_EQ(ad.to_double(), d);
  EXPECT_EQ(ad.to_float()[1], -2.25f);

  const std::vector<int64_t> i = {-5, 0, 1LL << 40, 7};
  write_npy(dir + "/i.npy", make_npy(i, {2, 2}));
  EXPECT_EQ(read_npy(dir + "/i.npy").to_int64(), i);

  const std::vector<int32_t> i32 = {3, -4, 5};
  const NpyArray a32 = read_npy((write_npy(dir + "/j.npy", make_npy(i32, {3})), dir + "/j.npy"));
  EXPECT_EQ(a32.descr(), "<i4");
  EXPECT_EQ(a32.to_int32(), i32);
  EXPECT_EQ(a32.to_double(), (std::vector<double>{3, -4, 5}));

  const std::vector<uint8_t> u = {0, 200, 255};
  write_npy(dir + "/u.npy", make_npy(u, {3}));
  const NpyArray au = read_npy(dir + "/u.npy");
  EXPECT_EQ(au.descr(), "|u1");
  EXPECT_EQ(au.to_int64(), (std::vector<int64_t>{0, 200, 255}));

  // A 0-d scalar and an empty array.
  write_npy(dir + "/s.npy", make_npy(std::vector<float>{2.5f}, {}));
  const NpyArray s = read_npy(dir + "/s.npy");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.to_float(), std::vector<float>{2.5f});
  write_npy(dir + "/e.npy", make_npy(std::vector<float>{}, {0, 3}));
  EXPECT_EQ(read_npy(dir + "/e.npy").size(), 0u);
}

TEST(Npy, MakeNpyChecksSize) {
  expect_error([] { make_npy(std::vector<float>(5), {2, 3}); }, ErrorCode::kInvalidSize, {"5 values", "(2, 3)"});
}

TEST(Npy, BigEndianHandBuilt) {
  const NpyArray f8 = parse(
      npy_bytes("{'descr': '>f8', 'fortran_order': False, 'shape': (3,), }", pack<double>({1.0, -0.5, 3e10}, true)));
  EXPECT_EQ(f8.to_double(), (std::vector<double>{1.0, -0.5, 3e10}));
  const NpyArray f4 =
      parse(npy_bytes("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }", pack<float>({0.25f, 7.f}, true)));
  EXPECT_EQ(f4.to_float(), (std::vector<float>{0.25f, 7.f}));
  // After parsing, data is little-endian, so writing it back gives an '<' file with the same values.
  EXPECT_EQ(f4.descr(), "<f4");
  const NpyArray i2 =
      parse(npy_bytes("{'descr': '>i2', 'fortran_order': False, 'shape': (3,), }", pack<int16_t>({-2, 300, 5}, true)));
  EXPECT_EQ(i2.to_int64(), (std::vector<int64_t>{-2, 300, 5}));
  const NpyArray u4 = parse(
      npy_bytes("{'descr': '>u4', 'fortran_order': False, 'shape': (1,), }", pack<uint32_t>({4000000000u}, true)));
  EXPECT_EQ(u4.to_int64(), (std::vector<int64_t>{4000000000LL}));
  const NpyArray b = parse(npy_bytes("{'descr': '|b1', 'fortran_order': False, 'shape': (2,), }", {1, 0}));
  EXPECT_EQ(b.kind, 'b');
  EXPECT_EQ(b.to_int64(), (std::vector<int64_t>{1, 0}));
  // float16: 1.0 = 0x3c00, -2.0 = 0xc000, 0.5 = 0x3800.
  const NpyArray h = parse(npy_bytes("{'descr': '<f2', 'fortran_order': False, 'shape': (3,), }",
                                     pack<uint16_t>({0x3c00, 0xc000, 0x3800}, false)));
  EXPECT_EQ(h.to_float(), (std::vector<float>{1.f, -2.f, 0.5f}));
}

TEST(Npy, FortranOrderTransposes) {
  // (2, 3) C-order values 0..5 stored column-major: 0 3 1 4 2 5.
  const NpyArray a = parse(
      npy_bytes("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }", pack<float>({0, 3, 1, 4, 2, 5}, false)));
  EXPECT_TRUE(a.fortran_order);
  EXPECT_EQ(a.to_float(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(a.to_int64(), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));

  // (2, 3, 4), big-endian doubles: element (i, j, k) = 100i + 10j + k at Fortran offset i + 2j + 6k.
  std::vector<double> stored(24);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) stored[i + 2 * j + 6 * k] = 100 * i + 10 * j + k;
  Bytes raw;
  for (double v : stored) {
    const Bytes e = pack<double>({v}, true);
    raw.insert(raw.end(), e.begin(), e.end());
  }
  const NpyArray b = parse(npy_bytes("{'descr': '>f8', 'fortran_order': True, 'shape': (2, 3, 4), }", raw));
  const std::vector<double> c = b.to_double();
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 4; ++k) EXPECT_EQ(c[12 * i + 4 * j + k], 100 * i + 10 * j + k);

  // Writing keeps the storage order; reading back gives the same C-order values.
  const std::string path = test::temp_dir() + "/f.npy";
  write_npy(path, b);
  const NpyArray back = read_npy(path);
  EXPECT_TRUE(back.fortran_order);
  EXPECT_EQ(back.to_double(), c);
}

TEST(Npy, HeaderVariants) {
  const Bytes data = pack<float>({1, 2}, false);
  // Format 2.0 and 3.0 (4-byte header length), double quotes, Python 2 long suffixes, no trailing comma.
  EXPECT_EQ(parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }", data, 2)).size(), 2u);
  EXPECT_EQ(parse(npy_bytes("{\"descr\": \"<f4\", \"fortran_order\": False, \"shape\": (2,)}", data, 3)).size(), 2u);
  const NpyArray l = parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1L, 2L), }", data));
  EXPECT_EQ(l.shape, (std::vector<size_t>{1, 2}));
  // A header over 65535 bytes makes the writer switch to format 2.0 (4-byte length).
  const Bytes big = serialize_npy(make_npy(std::vector<float>{1.5f}, std::vector<size_t>(25000, 1)));
  EXPECT_EQ(big[6], 2);
  const NpyArray b = parse(big);
  EXPECT_EQ(b.shape.size(), 25000u);
  EXPECT_EQ(b.to_float(), std::vector<float>{1.5f});
}

TEST(Npy, MalformedRejected) {
  const Bytes good =
      npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }", pack<float>({1, 2, 3, 4}, false));
  Bytes bad_magic = good;
  bad_magic[1] = 'X';
  expect_error([&] { parse(bad_magic); }, ErrorCode::kFormat, {"test.npy", "bad magic"});
  expect_error([&] { parse(Bytes(good.begin(), good.begin() + 40)); }, ErrorCode::kFormat,
               {"test.npy", "truncated .npy header"});
  expect_error([&] { parse(Bytes(good.begin(), good.end() - 3)); }, ErrorCode::kFormat,
               {"data holds 13 bytes", "(2, 2)", "needs 16", "truncated"});
  Bytes extra = good;
  extra.push_back(0);
  expect_error([&] { parse(extra); }, ErrorCode::kFormat, {"data holds 17 bytes"});
  Bytes version = good;
  version[6] = 9;
  expect_error([&] { parse(version); }, ErrorCode::kFormat, {"unsupported .npy format version 9"});
  expect_error([&] { parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, }", {})); }, ErrorCode::kFormat,
               {"bad header", "missing 'shape'"});
  expect_error([&] { parse(npy_bytes("{'descr': '<f4', 'fortran_order': Maybe, 'shape': (1,), }", {})); },
               ErrorCode::kFormat, {"expected True or False"});
  expect_error([&] { parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (-1,), }", {})); },
               ErrorCode::kFormat, {"non-negative integer"});
  expect_error([&] { parse(npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'x': 1}", {})); },
               ErrorCode::kFormat, {"unexpected key 'x'"});
  expect_error([&] { parse(npy_bytes("{'descr': '<c8', 'fortran_order': False, 'shape': (1,), }", Bytes(8))); },
               ErrorCode::kFormat, {"dtype '<c8' is not supported"});
  expect_error(
      [&] { parse(npy_bytes("{'descr': [('a', '<f4')], 'fortran_order': False, 'shape': (1,), }", Bytes(4))); },
      ErrorCode::kFormat, {"not supported"});
  expect_error([&] { parse(npy_bytes("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", Bytes(8))); },
               ErrorCode::kFormat, {"object array"});
  expect_error([] { read_npy("/nonexistent/skirt/x.npy"); }, ErrorCode::kIo, {"/nonexistent/skirt/x.npy"});
}

TEST(Npy, ConversionChecks) {
  expect_error(
      [] {
        make_npy(std::vector<float>{1.f, 1.5f}, {2}).to_int64();
      },
      ErrorCode::kInvalidValue, {"element 1", "not a whole number"});
  expect_error(
      [] {
        make_npy(std::vector<int64_t>{1, 1LL << 40}, {2}).to_int32();
      },
      ErrorCode::kInvalidValue, {"element 1", "int32"});
  NpyArray bad = make_npy(std::vector<float>{1.f}, {1});
  bad.data.pop_back();
  expect_error([&] { serialize_npy(bad); }, ErrorCode::kInvalidArgument, {"needs 4"});
}

// ---------------------------------------------------------------------------------------------------

std::map<std::string, NpyArray> sample_arrays() {
  std::map<std::string, NpyArray> m;
  m["v_template"] = make_npy(test::random_floats(30, 2), {10, 3});
  m["f"] = make_npy(std::vector<int64_t>{0, 1, 2, 2, 3, 0}, {2, 3});
  std::vector<double> w(64);
  for (size_t i = 0; i < w.size(); ++i) w[i] = 0.25 * (i % 4);  // compressible
  m["weights"] = make_npy(w, {16, 4});
  // A Fortran-order float32 (2, 3) built by hand: C-order values 0..5.
  NpyArray fo = make_npy(std::vector<float>{0, 3, 1, 4, 2, 5}, {2, 3});
  fo.fortran_order = true;
  m["fortran"] = fo;
  return m;
}

void expect_same(const std::map<std::string, NpyArray>& a, const std::map<std::string, NpyArray>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [k, v] : a) {
    ASSERT_TRUE(b.count(k)) << k;
    const NpyArray& w = b.at(k);
    EXPECT_EQ(v.kind, w.kind) << k;
    EXPECT_EQ(v.itemsize, w.itemsize) << k;
    EXPECT_EQ(v.shape, w.shape) << k;
    EXPECT_EQ(v.fortran_order, w.fortran_order) << k;
    EXPECT_EQ(v.data, w.data) << k;
  }
}

TEST(Npz, StoredAndCompressedRoundTrip) {
  const std::string dir = test::temp_dir();
  const auto arrays = sample_arrays();
  write_npz(dir + "/stored.npz", arrays, false);
  write_npz(dir + "/deflated.npz", arrays, true);
  std::vector<std::string> skipped;
  expect_same(arrays, read_npz(dir + "/stored.npz", &skipped));
  EXPECT_TRUE(skipped.empty());
  const auto back = read_npz(dir + "/deflated.npz");
  expect_same(arrays, back);
  EXPECT_EQ(back.at("fortran").to_float(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_LT(read_file(dir + "/deflated.npz").size(), read_file(dir + "/stored.npz").size());
  // Entries are named <key>.npy inside the archive.
  std::vector<std::string> names;
  const Bytes raw = read_file(dir + "/stored.npz");
  for_each_zip_entry(raw.data(), raw.size(), "x", [&](const std::string& n, Bytes&) { names.push_back(n); });
  EXPECT_EQ(names, (std::vector<std::string>{"f.npy", "fortran.npy", "v_template.npy", "weights.npy"}));
}

TEST(Npz, Zip64RecordsRead) {
  const auto arrays = sample_arrays();
  std::vector<ZipEntry> entries;
  for (const auto& [k, v] : arrays) entries.push_back({k + ".npy", serialize_npy(v)});
  for (bool compress : {false, true}) {
    const Bytes z = write_zip(entries, compress, /*force_zip64=*/true);
    const std::string path = test::temp_dir() + "/z64.npz";
    write_bytes(path, z);
    expect_same(arrays, read_npz(path));
  }
  // 70000 entries overflow the 16-bit count of the classic end record, so the zip64 one is written and used.
  std::vector<ZipEntry> many(70000);
  for (size_t i = 0; i < many.size(); ++i) many[i] = {"e" + std::to_string(i), {static_cast<unsigned char>(i)}};
  const Bytes z = write_zip(many, false);
  size_t count = 0;
  bool in_order = true;
  for_each_zip_entry(z.data(), z.size(), "many.zip", [&](const std::string& name, Bytes& data) {
    in_order = in_order && name == "e" + std::to_string(count) && data.size() == 1 && data[0] == (count & 0xff);
    ++count;
  });
  EXPECT_EQ(count, many.size());
  EXPECT_TRUE(in_order);
}

TEST(Npz, PythonZipfileInterop) {
  const auto m = read_npz(test::data_dir() + "/io/pyzipfile_savez.npz");
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m.at("a").to_float(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_TRUE(m.at("b").fortran_order);
  EXPECT_EQ(m.at("b").to_int64(), (std::vector<int64_t>{10, 11, 12, 13, 14, 15}));
}

TEST(Npz, ObjectStringAndForeignEntriesSkipped) {
  // A pickled object array (as SMPL-X's joint2num) next to a real one, plus a non-.npy file.
  const Bytes object = npy_bytes("{'descr': '|O', 'fortran_order': False, 'shape': (), }",
                                 {0x80, 0x02, 'c', 'n', 'u', 'm', 'p', 'y', '.', 0x2e});
  const Bytes text = npy_bytes("{'descr': '<U3', 'fortran_order': False, 'shape': (), }", Bytes(12, 0));
  std::vector<ZipEntry> entries = {{"joint2num.npy", object},
                                   {"bs_style.npy", text},
                                   {"f.npy", serialize_npy(make_npy(std::vector<int32_t>{0, 1, 2}, {1, 3}))},
                                   {"notes.txt", {'h', 'i'}}};
  const std::string path = test::temp_dir() + "/obj.npz";
  write_bytes(path, write_zip(entries, true));
  std::vector<std::string> skipped;
  const auto m = read_npz(path, &skipped);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m.at("f").to_int32(), (std::vector<int32_t>{0, 1, 2}));
  EXPECT_EQ(skipped, (std::vector<std::string>{"joint2num", "bs_style", "notes.txt"}));
  EXPECT_NO_THROW(read_npz(path));  // the out-param is optional
  // A numeric kind with an impossible size is damage, not something to skip.
  const Bytes f3 = npy_bytes("{'descr': '<f3', 'fortran_order': False, 'shape': (1,), }", Bytes(3, 0));
  write_bytes(path, write_zip({{"x.npy", f3}}, false));
  expect_error([&] { read_npz(path); }, ErrorCode::kFormat, {"entry 'x'", "dtype '<f3' is not supported"});
}

// Offsets of the first local header's fields in an archive written by write_zip.
constexpr size_t kMethodOffset = 8, kLocalHeaderSize = 30;

TEST(Npz, DamageRejected) {
  const std::string dir = test::temp_dir();
  std::map<std::string, NpyArray> one = {{"x", make_npy(test::random_floats(64, 3), {64})}};
  write_npz(dir + "/s.npz", one, false);
  write_npz(dir + "/c.npz", one, true);
  const Bytes stored = read_file(dir + "/s.npz"), packed = read_file(dir + "/c.npz");
  const size_t data_at = kLocalHeaderSize + std::string("x.npy").size();

  Bytes crc = stored;
  crc[data_at + 200] ^= 0x40;  // a byte inside the array payload
  write_bytes(dir + "/crc.npz", crc);
  expect_error([&] { read_npz(dir + "/crc.npz"); }, ErrorCode::kFormat,
               {"crc.npz", "entry 'x.npy'", "CRC-32 mismatch"});

  Bytes corrupt = packed;
  corrupt[data_at] = 0xFF;  // BFINAL=1, BTYPE=11: an invalid deflate block
  write_bytes(dir + "/corrupt.npz", corrupt);
  expect_error([&] { read_npz(dir + "/corrupt.npz"); }, ErrorCode::kFormat,
               {"entry 'x.npy'", "deflate data is corrupt"});

  write_bytes(dir + "/trunc.npz", Bytes(stored.begin(), stored.begin() + stored.size() / 2));
  expect_error([&] { read_npz(dir + "/trunc.npz"); }, ErrorCode::kFormat, {"trunc.npz", "truncated"});

  write_bytes(dir + "/magic.npz", Bytes(300, 'a'));
  expect_error([&] { read_npz(dir + "/magic.npz"); }, ErrorCode::kFormat, {"not a zip archive"});
  write_bytes(dir + "/tiny.npz", Bytes{'P', 'K'});
  expect_error([&] { read_npz(dir + "/tiny.npz"); }, ErrorCode::kFormat, {"not a zip archive"});

  // Method 12 (bzip2) in both headers.
  Bytes method = stored;
  method[kMethodOffset] = 12;
  const size_t cd = stored.size() - 22 - (46 + 5);  // one central record before the 22-byte end record
  ASSERT_EQ(method[cd], 0x50);
  method[cd + 10] = 12;
  write_bytes(dir + "/method.npz", method);
  expect_error([&] { read_npz(dir + "/method.npz"); }, ErrorCode::kFormat, {"compression method 12"});

  // A valid zip whose entry is a damaged .npy names the entry.
  Bytes npy = serialize_npy(one.at("x"));
  npy.resize(npy.size() - 8);
  write_bytes(dir + "/short.npz", write_zip({{"x.npy", npy}}, false));
  expect_error([&] { read_npz(dir + "/short.npz"); }, ErrorCode::kFormat, {"short.npz: entry 'x'", "truncated"});

  expect_error([] { read_npz("/nonexistent/skirt/x.npz"); }, ErrorCode::kIo, {"/nonexistent/skirt/x.npz"});
}

// Every prefix and many single-byte corruptions of an archive either read or throw skirt::Error.
TEST(Npz, DamagedBytesNeverCrash) {
  std::vector<ZipEntry> entries;
  for (const auto& [k, v] : sample_arrays()) entries.push_back({k + ".npy", serialize_npy(v)});
  for (bool compress : {false, true}) {
    const Bytes z = write_zip(entries, compress, /*force_zip64=*/compress);
    int errors = 0;
    auto attempt = [&](const Bytes& b) {
      try {
        for_each_zip_entry(b.data(), b.size(), "f.npz", [](const std::string& name, Bytes& data) {
          if (name.size() > 4 && name.compare(name.size() - 4, 4, ".npy") == 0)
            parse_npy(data.data(), data.size(), name);
        });
      } catch (const Error&) {
        ++errors;
      }
    };
    for (size_t n = 0; n < z.size(); ++n) attempt(Bytes(z.begin(), z.begin() + n));
    EXPECT_EQ(errors, static_cast<int>(z.size()));  // no strict prefix is a whole archive
    for (size_t i = 0; i < z.size(); ++i) {
      for (int v : {0x00, 0xFF, z[i] ^ 0x01}) {
        Bytes b = z;
        b[i] = static_cast<unsigned char>(v);
        attempt(b);
      }
    }
  }
}

TEST(Npz, WritesAtomicallyOverExisting) {
  const std::string path = test::temp_dir() + "/w.npz";
  write_npz(path, sample_arrays(), true);
  write_npz(path, {{"only", make_npy(std::vector<float>{1}, {1})}}, true);
  EXPECT_EQ(read_npz(path).size(), 1u);
  expect_error([] { write_npz("/nonexistent/skirt/w.npz", sample_arrays(), false); }, ErrorCode::kIo,
               {"/nonexistent/skirt/w.npz"});
}

}  // namespace
}  // namespace skirt::io
