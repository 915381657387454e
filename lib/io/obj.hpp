// obj.hpp: Wavefront .obj triangle meshes: positions, texture coordinates, normals and the three index
// lists of `f` records. Polygons are fan-triangulated; negative (relative) indices are resolved; `l`, `p`,
// groups, smoothing and material records are ignored. Indices here are 0-based.
#pragma once

#include <string>
#include <vector>

namespace skirt::io {

struct ObjMesh {
  std::vector<float> v;   // V*3 positions (a 4th w or trailing vertex colours are dropped)
  std::vector<float> vt;  // T*2 texture coordinates (a 3rd w is dropped)
  std::vector<float> vn;  // N*3 normals
  std::vector<int> f;     // F*3 position indices
  std::vector<int> ft;    // F*3 texture indices; empty when no corner has one, -1 for corners without
  std::vector<int> fn;    // F*3 normal indices; empty when no corner has one, -1 for corners without

  int num_faces() const { return static_cast<int>(f.size() / 3); }
};

// Throws kIo when the file cannot be read and kFormat ("mesh.obj line 12: ...") for malformed records or
// out-of-range indices.
ObjMesh read_obj(const std::string& path);
// Parses .obj text; `where` names it in errors.
ObjMesh parse_obj(const std::string& text, const std::string& where);

// Writes v/vt/vn and 1-based `f` records (a, a/b, a//c or a/b/c per corner; -1 entries are left out), atomically.
// Throws kInvalidSize/kInvalidArgument for inconsistent arrays or out-of-range indices.
void write_obj(const std::string& path, const ObjMesh& mesh);

}  // namespace skirt::io
