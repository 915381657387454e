// field_file.cpp: writer and validating reader of the LBS-field file format (field_file.hpp).
#include "field/field_file.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt::field {
namespace {

constexpr char kMagic[8] = {'S', 'K', 'R', 'T', 'F', 'L', 'D', '\0'};
constexpr uint32_t kVersion = 1;

struct Header {
  char magic[8];
  uint32_t version;
  uint32_t header_bytes;
  uint32_t num_joints, nx, ny, nz;
  float lo[3], hi[3];
  char key[64];
  uint64_t checksum;
};
static_assert(sizeof(Header) == 128, "field file header must be 128 bytes");

}  // namespace

uint64_t field_checksum(const float* data, size_t count) {
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < count; ++i) {
    uint32_t w;
    std::memcpy(&w, data + i, 4);
    h = (h ^ w) * 1099511628211ull;
  }
  return h;
}

void write_field_file(const std::string& path, const FieldFile& f) {
  f.grid.validate("write_field_file");
  require(f.num_joints > 0 && f.weights.size() == f.grid.voxels() * f.num_joints, ErrorCode::kInvalidSize,
          path + ": field size does not match its grid and joint count");
  Header h{};
  std::memcpy(h.magic, kMagic, 8);
  h.version = kVersion;
  h.header_bytes = sizeof(Header);
  h.num_joints = static_cast<uint32_t>(f.num_joints);
  h.nx = static_cast<uint32_t>(f.grid.n[0]);
  h.ny = static_cast<uint32_t>(f.grid.n[1]);
  h.nz = static_cast<uint32_t>(f.grid.n[2]);
  for (int k = 0; k < 3; ++k) h.lo[k] = f.grid.lo[k], h.hi[k] = f.grid.hi[k];
  std::memcpy(h.key, f.key.data(), std::min<size_t>(f.key.size(), sizeof(h.key)));
  h.checksum = field_checksum(f.weights.data(), f.weights.size());
  std::vector<unsigned char> bytes(sizeof(Header) + f.weights.size() * sizeof(float));
  std::memcpy(bytes.data(), &h, sizeof(Header));
  std::memcpy(bytes.data() + sizeof(Header), f.weights.data(), f.weights.size() * sizeof(float));
  write_file_atomic(path, bytes.data(), bytes.size());
}

FieldFile read_field_file(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  return parse_field_file(bytes.data(), bytes.size(), path);
}

FieldFile parse_field_file(const unsigned char* data, size_t n, const std::string& path) {
  require(n >= sizeof(Header), ErrorCode::kFormat,
          path + ": header: file is " + std::to_string(n) + " bytes, shorter than the 128-byte header");
  Header h;
  std::memcpy(&h, data, sizeof(Header));
  require(std::memcmp(h.magic, kMagic, 8) == 0, ErrorCode::kFormat, path + ": magic: not an LBS-field file");
  if (h.version > kVersion) {
    fail(ErrorCode::kVersion, path + ": version: file version " + std::to_string(h.version) +
                                  " is newer than this skirt (reads up to " + std::to_string(kVersion) + ")");
  }
  require(h.version == kVersion && h.header_bytes == sizeof(Header), ErrorCode::kFormat,
          path + ": version/header_bytes: unexpected values");
  FieldFile f;
  f.num_joints = static_cast<int>(h.num_joints);
  f.grid.n = {static_cast<int>(h.nx), static_cast<int>(h.ny), static_cast<int>(h.nz)};
  for (int k = 0; k < 3; ++k) f.grid.lo[k] = h.lo[k], f.grid.hi[k] = h.hi[k];
  require(h.num_joints >= 1 && h.num_joints <= 4096, ErrorCode::kFormat, path + ": num_joints: out of range");
  try {
    f.grid.validate("grid");
  } catch (const Error& e) {
    fail(ErrorCode::kFormat, path + ": " + e.what());
  }
  const size_t count = f.grid.voxels() * f.num_joints;
  require(n == sizeof(Header) + count * sizeof(float), ErrorCode::kFormat,
          path + ": payload: expected " + std::to_string(count * sizeof(float)) + " bytes of weights, found " +
              std::to_string(n - sizeof(Header)));
  f.weights.resize(count);
  std::memcpy(f.weights.data(), data + sizeof(Header), count * sizeof(float));
  require(field_checksum(f.weights.data(), count) == h.checksum, ErrorCode::kFormat,
          path + ": checksum: payload is damaged");
  f.key.assign(h.key, strnlen(h.key, sizeof(h.key)));
  return f;
}

}  // namespace skirt::field
