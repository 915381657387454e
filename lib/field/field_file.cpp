// field_file.cpp: writer and validating reader of the LBS-field cache file (field_file.hpp), sections of
// skirt's one container (base/container.hpp): "grid" (u32 J, nx, ny, nz, f32 lo[3], hi[3]), "key" and
// "weights".
#include "field/field_file.hpp"

#include <cstdint>
#include <cstring>

#include "base/container.hpp"
#include "base/error.hpp"
#include "base/fsutil.hpp"

namespace skirt::field {
namespace {

constexpr char kMagic[8] = {'S', 'K', 'R', 'T', 'F', 'L', 'D', '\0'};
// 1: a 128-byte header with an FNV-1a payload checksum (before the shared container); 2: the container.
constexpr uint32_t kVersion = 2;

struct GridSection {
  uint32_t num_joints, nx, ny, nz;
  float lo[3], hi[3];
};
static_assert(sizeof(GridSection) == 40, "grid section is 40 bytes");

}  // namespace

void write_field_file(const std::string& path, const FieldFile& f) {
  f.grid.validate("write_field_file");
  require(f.num_joints > 0 && f.weights.size() == f.grid.voxels() * f.num_joints, ErrorCode::kInvalidSize,
          path + ": field size does not match its grid and joint count");
  GridSection g{};
  g.num_joints = static_cast<uint32_t>(f.num_joints);
  g.nx = static_cast<uint32_t>(f.grid.n[0]);
  g.ny = static_cast<uint32_t>(f.grid.n[1]);
  g.nz = static_cast<uint32_t>(f.grid.n[2]);
  for (int k = 0; k < 3; ++k) g.lo[k] = f.grid.lo[k], g.hi[k] = f.grid.hi[k];
  BinWriter w;
  w.add("grid", &g, sizeof g);
  w.add("key", f.key);
  w.add("weights", f.weights);
  w.save(path, kMagic, kVersion);
}

FieldFile read_field_file(const std::string& path) {
  std::vector<unsigned char> bytes = read_file(path);
  return parse_field_file(bytes.data(), bytes.size(), path);
}

FieldFile parse_field_file(const unsigned char* data, size_t n, const std::string& path) {
  // Format 1 (before the container) is refused by its version; the cache then rebuilds the field.
  const BinReader r(std::vector<unsigned char>(data, data + n), path, kMagic, kVersion, "LBS-field", kVersion);
  const std::vector<unsigned char>& gb = r.bytes("grid");
  require(gb.size() == sizeof(GridSection), ErrorCode::kFormat,
          path + ": grid: " + std::to_string(gb.size()) + " bytes, expected " + std::to_string(sizeof(GridSection)));
  GridSection g;
  std::memcpy(&g, gb.data(), sizeof g);
  require(g.num_joints >= 1 && g.num_joints <= 4096, ErrorCode::kFormat, path + ": num_joints: out of range");
  FieldFile f;
  f.num_joints = static_cast<int>(g.num_joints);
  require(g.nx <= (1u << 20) && g.ny <= (1u << 20) && g.nz <= (1u << 20), ErrorCode::kFormat,
          path + ": grid: size out of range");
  f.grid.n = {static_cast<int>(g.nx), static_cast<int>(g.ny), static_cast<int>(g.nz)};
  for (int k = 0; k < 3; ++k) f.grid.lo[k] = g.lo[k], f.grid.hi[k] = g.hi[k];
  try {
    f.grid.validate("grid");
  } catch (const Error& e) {
    fail(ErrorCode::kFormat, path + ": " + e.what());
  }
  f.key = r.text("key");
  require(f.key.size() <= 64, ErrorCode::kFormat, path + ": key: longer than 64 characters");
  const std::vector<unsigned char>& wb = r.bytes("weights");
  const size_t count = f.grid.voxels() * f.num_joints;
  require(wb.size() == count * sizeof(float), ErrorCode::kFormat,
          path + ": weights: expected " + std::to_string(count * sizeof(float)) + " bytes, found " +
              std::to_string(wb.size()));
  f.weights.resize(count);
  std::memcpy(f.weights.data(), wb.data(), wb.size());
  return f;
}

}  // namespace skirt::field
