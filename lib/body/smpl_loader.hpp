// smpl_loader.hpp: BodyModel from a user's SMPL-family .npz (SMPL, SMPL+H, SMPL-X, or any LBS template
// with the same keys). We never ship these files or anything derived from them; users convert their
// .pkl once (e.g. smplx's tools/clean_ch.py + np.savez, or body-models' convert-smpl-pkl).
//
// Entries read (float32/float64, any int type, C or Fortran order; object, string ('<U', '|S') and other
// non-numeric entries such as SMPL's bs_style or scipy's format are skipped; unknown keys are ignored):
//   v_template     (V, 3)                     required
//   f              (F, 3)                     required, vertex indices
//   weights        (V, J)                     required; rows are renormalised to sum to 1 (|sum − 1| > 1e-3
//                                             is an error)
//   kintree_table  (2, J)                     required; parents = row 0, root's entry (−1 or ≥ J, e.g.
//                                             4294967295) -> −1; must list parents before children
//   J_regressor    (J, V) dense, or scipy sparse saved as separate arrays:
//                  J_regressor_data, J_regressor_indices, J_regressor_indptr, J_regressor_shape = (J, V);
//                  CSC when len(indptr) = V + 1, CSR when len(indptr) = J + 1 (the layout is inferred from
//                  indptr; an optional J_regressor_format entry is not needed). Densified.
//   shapedirs      (V, 3, S)  optional (also (V*3, S)); SMPL-X's trailing 100 expression directions
//                  (S = 400 -> 300 shape; S = 20 in v1.0 -> 10 shape) are dropped
//   posedirs       (V, 3, P) or (V*3, P) or (P, V*3) optional; P must be 9(J_file − 1)
//   vt (T, 2), ft (F, 3)                      optional UV atlas; else SmplLoadOptions::uv_obj
// Model kinds by joint count: 24 "smpl", 52 "smplh", 55 "smplx", other "lbs" (any tree works).
// SMPL-X and SMPL+H are merged to 22 joints as SkiRT's get_body_lbsw (lib/utils_model.py: every model
// but 'smpl' keeps joints 0-21): the weights of jaw (22), eyes (23, 24) and fingers (SMPL-X 25-54,
// SMPL+H 22-51) are added to their nearest ancestor ≤ 21 (head for jaw/eyes, the wrists for fingers);
// regressor rows 0-21 are kept; posedirs keep the first 9·21 columns (the body joints' features), which
// is exact when the dropped joints have zero pose. SMPL keeps its 24 joints.
#pragma once

#include <string>

#include "body/body_model.hpp"

namespace skirt::body {

struct SmplLoadOptions {
  std::string uv_obj;    // .obj whose vt/ft give the UV atlas when the .npz has none ("" = none)
  int keep_joints = -1;  // merge to the first N joints (weights to the nearest ancestor < N); −1 = 22 for
                         // SMPL-X and SMPL+H, all joints otherwise; 0 = keep all
  int max_betas = -1;    // keep at most this many shape directions (−1 = all shape directions)
};

// Throws kIo (unreadable file), kFormat ("model.npz: missing entry 'weights'", "model.npz: entry
// 'weights': shape (10, 4), expected (V=12, J=4)", ...) or kInvalidValue (NaN/Inf, bad indices).
BodyModel load_smpl_npz(const std::string& path, const SmplLoadOptions& options = {});

// Standard joint names of the SMPL family (SMPL 24, SMPL+H 52, SMPL-X 55); "joint_<k>" beyond them.
std::vector<std::string> smpl_family_joint_names(int num_joints);

// Merges a model's joints to its first `keep` joints: weights of every dropped joint go to its nearest
// ancestor < keep, regressor rows and names are truncated, posedirs keep the first 9(keep − 1) columns.
void merge_joints(BodyModel& model, int keep);

}  // namespace skirt::body
