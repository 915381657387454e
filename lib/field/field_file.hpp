// field_file.hpp: the LBS-field file, a small versioned binary (host byte order, little-endian on
// every supported machine). Layout: a 128-byte header, then J * nx * ny * nz float32 weights laid out
// [J][nz][ny][nx]. Header: magic "SKRTFLD\0", u32 version (1), u32 header bytes (128), u32 J, nx, ny,
// nz, f32 lo[3], hi[3], char key[64] (hex SHA-256 of the inputs, see LbsField::cache_key), u64
// checksum of the payload (64-bit FNV-1a over its 32-bit words).
#pragma once

#include <string>
#include <vector>

#include "field/field_grid.hpp"

namespace skirt::field {

struct FieldFile {
  GridSpec grid;
  int num_joints = 0;
  std::string key;             // 64 hex characters, or "" when unknown
  std::vector<float> weights;  // [J][nz][ny][nx]
};

// Writes atomically (temp file + rename). Throws kIo.
void write_field_file(const std::string& path, const FieldFile& f);

// Reads and checks magic, version, sizes, grid and checksum; throws kIo (cannot read), kVersion
// (newer file) or kFormat (damaged) naming the path and the field that failed.
FieldFile read_field_file(const std::string& path);
// The same from the file's bytes in memory; `where` names it in errors.
FieldFile parse_field_file(const unsigned char* bytes, size_t n, const std::string& where);

// The payload checksum (exposed for tests).
uint64_t field_checksum(const float* data, size_t count);

}  // namespace skirt::field
