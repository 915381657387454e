// body_model.hpp: BodyModel, an SMPL-family body in host memory: the canonical template mesh, its
// UV atlas, the kinematic tree, skinning weights, joint regressor and optional blend shapes. Filled by
// the procedural body (procedural_body.hpp) or by a user's SMPL/SMPL+H/SMPL-X .npz (smpl_loader.hpp).
#pragma once

#include <string>
#include <vector>

namespace skirt::body {

struct BodyModel {
  std::string name;                      // "procedural", "smpl", "smplx", ...
  int num_vertices = 0;                  // V
  int num_joints = 0;                    // J (24 for SMPL and the procedural body, 22 for merged SMPL-X)
  std::vector<float> vertices;           // V*3, canonical rest pose (zero pose, zero shape), metres, y up
  std::vector<int> faces;                // F*3, counter-clockwise seen from outside (outward normals)
  std::vector<float> uvs;                // T*2, UV atlas coordinates in [0,1] (v up, as .obj vt)
  std::vector<int> uv_faces;             // F*3, indices into uvs (seams: a vertex may have several uvs)
  std::vector<float> weights;            // V*J skinning weights, rows sum to 1
  std::vector<int> parents;              // J, parents[0] = -1; read from kintree_table, never hard-coded
  std::vector<std::string> joint_names;  // J
  std::vector<float> joint_regressor;    // J*V dense (sparse files are densified on load)
  std::vector<float> rest_joints;        // J*3 joints of the rest template (regressor applied)
  int num_shape = 0;                     // S shape coefficients (0 if none)
  std::vector<float> shapedirs;          // V*3*S, laid out [v][xyz][s]
  int num_pose_basis = 0;                // P = 9*(J-1) when pose blend shapes exist, else 0
  std::vector<float> posedirs;           // V*3*P, laid out [v][xyz][p]

  int num_faces() const { return static_cast<int>(faces.size() / 3); }
};

}  // namespace skirt::body
