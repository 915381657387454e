// field_file.hpp: the LBS-field cache file: skirt's container (base/container.hpp, magic "SKRTFLD\0",
// format 2) with the grid (joints, cells, bounds), the key (hex SHA-256 of the inputs, see
// LbsField::cache_key) and the weights, float32 laid out [J][nz][ny][nx].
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

}  // namespace skirt::field
