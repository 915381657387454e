// procedural_body.cpp: assembles the BodyModel from the shape, mesh, weights, regressor and atlas.
#include "body/procedural_body.hpp"

#include <cmath>
#include <string>

#include "base/error.hpp"
#include "body/procedural_mesh.hpp"
#include "body/procedural_shape.hpp"
#include "body/procedural_skinning.hpp"
#include "body/procedural_uv.hpp"

namespace skirt::body {
namespace {

template <typename T>
void check_range(const char* name, T value, T lo, T hi) {
  if (!(value >= lo && value <= hi))
    fail(ErrorCode::kInvalidArgument, std::string("make_procedural_body: ProceduralBodyParams.") + name + " = " +
                                          std::to_string(value) + " is outside [" + std::to_string(lo) + ", " +
                                          std::to_string(hi) + "]");
}

}  // namespace

BodyModel make_procedural_body(const ProceduralBodyParams& params) {
  check_range("height", params.height, 1.2f, 2.1f);
  check_range("girth", params.girth, 0.7f, 1.5f);
  check_range("hips", params.hips, 0.7f, 1.5f);
  check_range("target_vertices", params.target_vertices, 2000, 40000);
  const ProceduralShape shape = make_procedural_shape(params);
  const TriMesh mesh = make_procedural_mesh(shape, params.target_vertices);
  BodyModel b;
  b.name = "procedural";
  b.num_vertices = mesh.num_vertices();
  b.num_joints = kProceduralJoints;
  b.vertices = mesh.v;
  b.faces = mesh.f;
  UvAtlas atlas = make_procedural_uv_atlas(shape, mesh);
  b.uvs = std::move(atlas.uvs);
  b.uv_faces = std::move(atlas.uv_faces);
  b.weights = procedural_skinning_weights(shape, mesh);
  b.parents.assign(shape.parents.begin(), shape.parents.end());
  b.joint_names.assign(shape.names.begin(), shape.names.end());
  b.joint_regressor = procedural_joint_regressor(shape, mesh, b.rest_joints);
  return b;
}

}  // namespace skirt::body
