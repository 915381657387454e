// test_io_reader_edges.cpp: reader behaviour an outside check of third-party files asked for (issue 16,
// items 5 and 6): PLY line ends (LF, CRLF, lone CR), has_normals of an empty cloud from the header, PLY
// files without a 'vertex' element, binary elements without properties and a huge count (once a hang),
// zip64 end records with saturated disk fields, and read_file on directories, FIFOs, devices and
// oversized files (once an exabyte request, a blocked open and unbounded growth).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/npy.hpp"
#include "io/ply.hpp"
#include "io/zip.hpp"
#include "test_support.hpp"

namespace skirt::io {
namespace {

using test::expect_error;

std::string write_text(const std::string& name, const std::string& text) {
  const std::string path = test::temp_dir() + "/" + name;
  write_file_atomic(path, text);
  return path;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = 0; (at = s.find(from, at)) != std::string::npos; at += to.size()) s.replace(at, from.size(), to);
  return s;
}

const char* kAsciiCloud =
    "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 2\nproperty float x\nproperty float y\n"
    "property float z\nproperty float nx\nproperty float ny\nproperty float nz\nend_header\n"
    "1 2 3 0 0 1\n4 5 6 0 1 0\n";

TEST(PlyLineEnds, LfCrlfAndLoneCrReadAlike) {
  for (const char* eol : {"\n", "\r\n", "\r"}) {
    const std::string text = replace_all(kAsciiCloud, "\n", eol);
    const PlyData d = parse_ply(reinterpret_cast<const unsigned char*>(text.data()), text.size(), "cloud.ply");
    ASSERT_EQ(d.num_points(), 2u) << "eol " << int(eol[0]);
    EXPECT_EQ(d.positions, (std::vector<float>{1, 2, 3, 4, 5, 6}));
    EXPECT_EQ(d.normals, (std::vector<float>{0, 0, 1, 0, 1, 0}));
  }
}

// A binary body after a lone-CR header: its first byte is 0x0A, which must not be taken as a line end.
TEST(PlyLineEnds, LoneCrHeaderWithBinaryBodyStartingWithLf) {
  std::string text =
      "ply\rformat binary_little_endian 1.0\relement vertex 1\rproperty float x\r"
      "property float y\rproperty float z\rend_header\r";
  const float xyz[3] = {0, 1, 2};
  std::string body(reinterpret_cast<const char*>(xyz), sizeof xyz);
  body[0] = '\n';  // x's lowest byte: 0x0A (a denormal, still a float)
  text += body;
  const PlyData d = parse_ply(reinterpret_cast<const unsigned char*>(text.data()), text.size(), "cr.ply");
  ASSERT_EQ(d.num_points(), 1u);
  float x0;
  std::memcpy(&x0, body.data(), 4);
  EXPECT_EQ(d.positions[0], x0);
  EXPECT_EQ(d.positions[1], 1.f);
  EXPECT_EQ(d.positions[2], 2.f);
}

TEST(PlyHeader, HasNormalsOfAnEmptyCloudComesFromTheHeader) {
  const std::string with = write_text("empty_n.ply",
                                      "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\n"
                                      "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
                                      "end_header\n");
  const std::string without =
      write_text("empty.ply",
                 "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\n"
                 "end_header\n");
  const PlyData a = read_ply(with), b = read_ply(without);
  EXPECT_EQ(a.num_points(), 0u);
  EXPECT_TRUE(a.has_normals);
  EXPECT_FALSE(b.has_normals);
  EXPECT_TRUE(read_ply(write_text("full.ply", kAsciiCloud)).has_normals);
}

// Decision: no 'vertex' element is an error naming what the header declares (not an empty cloud).
TEST(PlyHeader, NoVertexElementIsRefusedNamingTheElementsFound) {
  const std::string named_otherwise =
      write_text("point.ply",
                 "ply\nformat ascii 1.0\nelement point 2\nproperty float x\nproperty float y\nproperty float z\n"
                 "element face 0\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 1 1\n");
  expect_error([&] { read_ply(named_otherwise); }, ErrorCode::kFormat,
               {"point.ply", "no 'vertex' element", "'point' (2)", "'face' (0)"});
  const std::string none = write_text("none.ply", "ply\nformat ascii 1.0\nend_header\n");
  expect_error([&] { read_ply(none); }, ErrorCode::kFormat, {"no 'vertex' element", "declares no elements"});
}

// Once a loop of `count` empty iterations: an element without properties consumes no input. The count is
// bounded (4e9, seconds of looping) so the old behaviour fails the time check instead of hanging.
TEST(PlyBinary, ElementWithoutPropertiesAndHugeCountDoesNotHang) {
  std::string text =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nelement nothing 4000000000\nend_header\n";
  const float xyz[3] = {1, 2, 3};
  text.append(reinterpret_cast<const char*>(xyz), sizeof xyz);
  const auto t0 = std::chrono::steady_clock::now();
  const PlyData d = parse_ply(reinterpret_cast<const unsigned char*>(text.data()), text.size(), "empty_elem.ply");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  EXPECT_EQ(d.positions, (std::vector<float>{1, 2, 3}));
}

TEST(Zip64, SaturatedDiskFieldsOfTheClassicEndRecordAreRead) {
  NpyArray a = make_npy(std::vector<float>{1, 2, 3}, {3});
  const std::vector<unsigned char> z = write_zip({{"a.npy", serialize_npy(a)}}, false, /*force_zip64=*/true);
  std::vector<unsigned char> b = z;
  const size_t eocd = b.size() - 22;  // no archive comment
  ASSERT_EQ(b[eocd], 0x50);
  ASSERT_EQ(b[eocd + 3], 0x06);
  for (int k = 4; k < 8; ++k) b[eocd + k] = 0xFF;  // "number of this disk", "disk of the central directory"
  std::vector<std::string> names;
  for_each_zip_entry(b.data(), b.size(), "ffff.npz",
                     [&](const std::string& n, std::vector<unsigned char>&) { names.push_back(n); });
  EXPECT_EQ(names, std::vector<std::string>{"a.npy"});
  // A real multi-disk archive (the zip64 record names disk 1) is still refused.
  std::vector<unsigned char> m = z;
  const size_t loc = m.size() - 22 - 20;
  ASSERT_EQ(m[loc + 3], 0x07);
  const size_t z64 = static_cast<size_t>(m[loc + 8]) | (static_cast<size_t>(m[loc + 9]) << 8);
  m[z64 + 16] = 1;
  expect_error([&] { for_each_zip_entry(m.data(), m.size(), "multi.npz", [](auto&, auto&) {}); }, ErrorCode::kFormat,
               {"multi.npz", "multi-disk"});
}

TEST(ReadFile, RefusesADirectory) {
  expect_error([] { read_file(test::temp_dir()); }, ErrorCode::kIo, {"is a directory", "expected a regular file"});
  expect_error([] { read_ply(test::temp_dir()); }, ErrorCode::kIo, {"is a directory"});
}

// Once blocked forever in open() waiting for a writer. A writer shows up after 3 s, so a reader that
// blocks fails the time check rather than hanging the suite.
TEST(ReadFile, RefusesAFifoWithoutBlocking) {
  const std::string fifo = test::temp_dir() + "/pipe.npz";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::seconds(3));
    const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);  // fails (ENXIO) when no reader waits
    if (fd >= 0) ::close(fd);
  });
  const auto t0 = std::chrono::steady_clock::now();
  expect_error([&] { read_npz(fifo); }, ErrorCode::kIo, {"pipe.npz", "FIFO"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  writer.join();
}

// Once grew memory without end.
TEST(ReadFile, RefusesADevice) {
  expect_error([] { read_npz("/dev/zero"); }, ErrorCode::kIo, {"/dev/zero", "a device"});
}

TEST(ReadFile, RefusesAFileAboveTheLimit) {
  const std::string path = write_text("big.bin", std::string(1000, 'x'));
  EXPECT_EQ(read_file(path, 1000).size(), 1000u);
  expect_error([&] { read_file(path, 999); }, ErrorCode::kIo, {"big.bin", "1000 bytes", "999"});
  EXPECT_TRUE(is_regular_file(path));
  EXPECT_FALSE(is_regular_file(test::temp_dir()));
  EXPECT_FALSE(is_regular_file("/dev/zero"));
}

}  // namespace
}  // namespace skirt::io
