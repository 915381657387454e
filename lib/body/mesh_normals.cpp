// mesh_normals.cpp: area-weighted vertex normals (the unnormalised cross product of a face is twice its
// area times its unit normal, so summing cross products weights each face by its area).
#include "body/mesh_normals.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"

namespace skirt::body {

void compute_vertex_normals(const std::vector<float>& v, const std::vector<int>& f, std::vector<float>& n) {
  require(v.size() % 3 == 0, ErrorCode::kInvalidSize,
          "compute_vertex_normals: vertex array size is not a multiple of 3");
  require(f.size() % 3 == 0, ErrorCode::kInvalidSize, "compute_vertex_normals: face array size is not a multiple of 3");
  const int nv = static_cast<int>(v.size() / 3);
  std::vector<double> acc(v.size(), 0.0);
  for (size_t t = 0; t < f.size(); t += 3) {
    const int a = f[t], b = f[t + 1], c = f[t + 2];
    if (a < 0 || b < 0 || c < 0 || a >= nv || b >= nv || c >= nv)
      fail(ErrorCode::kInvalidValue, "compute_vertex_normals: face " + std::to_string(t / 3) +
                                         " has an index outside [0, " + std::to_string(nv) + ")");
    double e1[3], e2[3];
    for (int k = 0; k < 3; ++k) {
      e1[k] = double(v[3 * b + k]) - v[3 * a + k];
      e2[k] = double(v[3 * c + k]) - v[3 * a + k];
    }
    const double cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; ++k) {
      acc[3 * a + k] += cr[k];
      acc[3 * b + k] += cr[k];
      acc[3 * c + k] += cr[k];
    }
  }
  n.assign(v.size(), 0.f);
  for (int i = 0; i < nv; ++i) {
    const double len =
        std::sqrt(acc[3 * i] * acc[3 * i] + acc[3 * i + 1] * acc[3 * i + 1] + acc[3 * i + 2] * acc[3 * i + 2]);
    if (len > 0)
      for (int k = 0; k < 3; ++k) n[3 * i + k] = static_cast<float>(acc[3 * i + k] / len);
  }
}

}  // namespace skirt::body
