// ply.hpp: Stanford .ply point clouds and meshes: positions, optional normals and rgb colours, and
// triangulated faces. Reads ascii, binary_little_endian and binary_big_endian files with properties of any
// type (char..double, or the int8..float64 spellings) in any order, header lines ending in LF, CRLF or a
// lone CR; other properties and elements are skipped. Points come from the element named 'vertex': a
// file without one (points under another name, or no elements at all) is refused with kFormat naming
// the elements it declares. Writes ascii or binary (default little-endian) with normals and optional colour.
#pragma once

#include <string>
#include <vector>

namespace skirt::io {

struct PlyData {
  std::vector<float> positions;       // N*3 (x y z)
  std::vector<float> normals;         // N*3 (nx ny nz) or empty
  std::vector<unsigned char> colors;  // N*3 rgb or empty (red/green/blue, r/g/b or diffuse_*; float 0..1 scaled)
  std::vector<int> faces;             // F*3, polygons fan-triangulated, 0-based
  // What the header declares for the vertex element (true for an empty cloud with nx ny nz too);
  // read_ply sets them, write_ply ignores them.
  bool has_normals = false, has_colors = false;

  size_t num_points() const { return positions.size() / 3; }
};

enum class PlyFormat { kAscii, kBinaryLE, kBinaryBE };

// Throws kIo if unreadable and kFormat with the file, line or element index and field for malformed data
// ("frame_0012.ply line 9: expected 6 properties, found 3", "frame.ply: vertex 12: file ends early (binary)").
// Tolerated quirks: unknown header lines (old Blender wrote bare text), trailing face lists missing from an
// ascii vertex line (read as empty), faces with fewer than 3 corners (dropped).
PlyData read_ply(const std::string& path);
PlyData parse_ply(const unsigned char* bytes, size_t n, const std::string& where);

// Writes `vertex` (float x y z [nx ny nz] [uchar red green blue]) and, when there are faces, `face`
// (uchar count, int indices) elements, atomically. Throws kInvalidSize/kInvalidArgument for inconsistent arrays.
void write_ply(const std::string& path, const PlyData& data, PlyFormat format = PlyFormat::kBinaryLE);

// Colours that show normals the way the SkiRT/POP reference exports them: rgb = (n * 0.5 + 0.5) * 255,
// rounded and clamped (SkiRT writes n * 127.5 + 128 truncated, which is the same). Throws kInvalidSize
// unless normals.size() is a multiple of 3.
std::vector<unsigned char> normal_colors(const std::vector<float>& normals);

}  // namespace skirt::io
