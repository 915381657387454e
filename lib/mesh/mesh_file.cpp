// mesh_file.cpp: write_mesh, over io::write_ply and io::write_obj (both atomic).
#include "mesh/mesh_file.hpp"

#include <algorithm>
#include <cctype>

#include "base/error.hpp"
#include "body/mesh_normals.hpp"
#include "io/obj.hpp"
#include "io/ply.hpp"

namespace skirt::mesh {

void write_mesh(const std::string& path, const body::TriMesh& m, const std::vector<float>& normals) {
  std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  require(ext == ".ply" || ext == ".obj", ErrorCode::kInvalidArgument,
          "write_mesh: " + path + ": the extension must be .ply or .obj");
  std::vector<float> nrm = normals;
  if (nrm.empty()) body::compute_vertex_normals(m.v, m.f, nrm);
  if (ext == ".ply") {
    io::PlyData d;
    d.positions = m.v;
    d.normals = std::move(nrm);
    d.faces = m.f;
    io::write_ply(path, d);
  } else {
    io::ObjMesh o;
    o.v = m.v;
    o.vn = std::move(nrm);
    o.f = m.f;
    o.fn = m.f;
    io::write_obj(path, o);
  }
}

}  // namespace skirt::mesh
