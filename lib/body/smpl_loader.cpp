// smpl_loader.cpp: reads SMPL-family .npz files into a BodyModel (layouts in smpl_loader.hpp) and
// merges SMPL-X's 55 joints to the 22 SkiRT uses.
#include "body/smpl_loader.hpp"

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/npy.hpp"
#include "io/obj.hpp"
#include "io/zip.hpp"

namespace skirt::body {

namespace {

using Arrays = std::map<std::string, io::NpyArray>;

std::string shape_str(const std::vector<size_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + (s.size() == 1 ? ",)" : ")");
}

struct Reader {
  const std::string& path;
  const Arrays& a;

  std::string where(const std::string& key) const { return path + ": entry '" + key + "'"; }
  bool has(const std::string& key) const { return a.count(key) > 0; }
  const io::NpyArray& get(const std::string& key) const {
    auto it = a.find(key);
    if (it == a.end()) fail(ErrorCode::kFormat, path + ": missing entry '" + key + "'");
    return it->second;
  }
  [[noreturn]] void bad_shape(const std::string& key, const std::string& expected) const {
    fail(ErrorCode::kFormat, where(key) + ": shape " + shape_str(get(key).shape) + ", expected " + expected);
  }
  // Float values with a finiteness check; numeric kinds only (bool is rejected).
  std::vector<float> floats(const std::string& key) const {
    const io::NpyArray& x = get(key);
    if (x.kind == 'b') fail(ErrorCode::kFormat, where(key) + ": boolean array, expected numbers");
    std::vector<float> v = x.to_float();
    for (size_t i = 0; i < v.size(); ++i)
      if (!std::isfinite(v[i]))
        fail(ErrorCode::kInvalidValue, where(key) + ": element " + std::to_string(i) + " is NaN/Inf");
    return v;
  }
  std::vector<int64_t> ints(const std::string& key) const {
    const io::NpyArray& x = get(key);
    try {
      return x.to_int64();
    } catch (const Error& e) {
      fail(ErrorCode::kFormat, where(key) + ": expected integers (" + e.what() + ")");
    }
  }
  // Index arrays (F, 3) within [0, n).
  std::vector<int> triangles(const std::string& key, size_t n, const std::string& what) const {
    const io::NpyArray& x = get(key);
    if (x.shape.size() != 2 || x.shape[1] != 3 || x.shape[0] == 0) bad_shape(key, "(F, 3)");
    const std::vector<int64_t> v = ints(key);
    std::vector<int> out(v.size());
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] < 0 || static_cast<size_t>(v[i]) >= n)
        fail(ErrorCode::kInvalidValue, where(key) + ": index " + std::to_string(v[i]) + " at element " +
                                           std::to_string(i) + " is outside [0, " + std::to_string(n) + ") " + what);
      out[i] = static_cast<int>(v[i]);
    }
    return out;
  }
};

// Dense (J, V) regressor from dense or scipy-sparse entries.
std::vector<float> read_regressor(const Reader& r, size_t J, size_t V) {
  const std::string key = "J_regressor";
  if (r.has(key)) {
    const io::NpyArray& x = r.get(key);
    if (x.shape.size() != 2 || x.shape[0] != J || x.shape[1] != V)
      r.bad_shape(key, "(J=" + std::to_string(J) + ", V=" + std::to_string(V) + ")");
    return r.floats(key);
  }
  if (!r.has(key + "_data"))
    fail(ErrorCode::kFormat, r.path +
                                 ": missing entry 'J_regressor' (dense) or 'J_regressor_data', "
                                 "'J_regressor_indices', 'J_regressor_indptr' (scipy sparse)");
  const std::vector<float> data = r.floats(key + "_data");
  const std::vector<int64_t> indices = r.ints(key + "_indices");
  const std::vector<int64_t> indptr = r.ints(key + "_indptr");
  if (r.has(key + "_shape")) {
    const std::vector<int64_t> s = r.ints(key + "_shape");
    if (s.size() != 2 || s[0] != static_cast<int64_t>(J) || s[1] != static_cast<int64_t>(V))
      fail(ErrorCode::kFormat,
           r.where(key + "_shape") + ": expected [J=" + std::to_string(J) + ", V=" + std::to_string(V) + "]");
  }
  if (indices.size() != data.size())
    fail(ErrorCode::kFormat, r.where(key + "_indices") + ": " + std::to_string(indices.size()) + " indices for " +
                                 std::to_string(data.size()) + " values in 'J_regressor_data'");
  // CSC compresses columns (vertices): indptr has V+1 entries, indices are rows (joints). CSR the reverse.
  bool csc;
  if (indptr.size() == V + 1)
    csc = true;
  else if (indptr.size() == J + 1)
    csc = false;
  else
    fail(ErrorCode::kFormat, r.where(key + "_indptr") + ": " + std::to_string(indptr.size()) +
                                 " entries, expected V+1 = " + std::to_string(V + 1) +
                                 " (CSC) or J+1 = " + std::to_string(J + 1) + " (CSR)");
  const size_t outer = csc ? V : J, inner = csc ? J : V;
  if (indptr.front() != 0 || indptr.back() != static_cast<int64_t>(data.size()))
    fail(ErrorCode::kFormat,
         r.where(key + "_indptr") + ": must start at 0 and end at nnz = " + std::to_string(data.size()));
  // The whole of indptr is checked before any of it is used as a range into indices and data.
  for (size_t o = 0; o < outer; ++o)
    if (indptr[o + 1] < indptr[o])
      fail(ErrorCode::kFormat, r.where(key + "_indptr") + ": decreasing at " + std::to_string(o));
  std::vector<float> dense(J * V, 0.f);
  for (size_t o = 0; o < outer; ++o) {
    for (int64_t k = indptr[o]; k < indptr[o + 1]; ++k) {
      if (indices[k] < 0 || static_cast<size_t>(indices[k]) >= inner)
        fail(ErrorCode::kInvalidValue, r.where(key + "_indices") + ": index " + std::to_string(indices[k]) +
                                           " outside [0, " + std::to_string(inner) + ")");
      const size_t j = csc ? indices[k] : o, v = csc ? o : indices[k];
      dense[j * V + v] += data[k];
    }
  }
  return dense;
}

// Blend-shape directions to [v][xyz][k] from (V,3,K) or (V*3,K), or (K,V*3) when `allow_transposed`.
std::vector<float> read_dirs(const Reader& r, const std::string& key, size_t V, size_t* K, bool allow_transposed) {
  const io::NpyArray& x = r.get(key);
  const std::vector<float> v = r.floats(key);
  if (x.shape.size() == 3 && x.shape[0] == V && x.shape[1] == 3) {
    *K = x.shape[2];
    return v;
  }
  if (x.shape.size() == 2 && x.shape[0] == V * 3) {
    *K = x.shape[1];
    return v;
  }
  if (allow_transposed && x.shape.size() == 2 && x.shape[1] == V * 3) {
    *K = x.shape[0];
    std::vector<float> t(v.size());
    for (size_t k = 0; k < *K; ++k)
      for (size_t i = 0; i < V * 3; ++i) t[i * *K + k] = v[k * V * 3 + i];
    return t;
  }
  r.bad_shape(key, "(V=" + std::to_string(V) + ", 3, K) or (V*3, K)" + (allow_transposed ? " or (K, V*3)" : ""));
}

// Keeps the first `keep` of K directions per (v, xyz) row.
std::vector<float> truncate_dirs(const std::vector<float>& d, size_t rows, size_t K, size_t keep) {
  std::vector<float> out(rows * keep);
  for (size_t i = 0; i < rows; ++i)
    for (size_t k = 0; k < keep; ++k) out[i * keep + k] = d[i * K + k];
  return out;
}

// Like io::read_npz, but also skips string arrays ('<U3' bs_style from a pickled SMPL dict saved with
// np.savez, '|S3' format from scipy's save_npz) and any other non-numeric entry: they carry nothing we use.
Arrays read_numeric_npz(const std::string& path) {
  const std::vector<unsigned char> bytes = read_file(path);
  Arrays out;
  io::for_each_zip_entry(bytes.data(), bytes.size(), path, [&](const std::string& name, std::vector<unsigned char>& d) {
    if (name.size() < 4 || name.compare(name.size() - 4, 4, ".npy") != 0) return;
    const std::string key = name.substr(0, name.size() - 4), where = path + ": entry '" + key + "'";
    const io::NpyHeader h = io::parse_npy_header(d.data(), d.size(), where);
    const std::string& t = h.descr;
    if (t.size() < 2 || std::string("<>|=").find(t[0]) == std::string::npos ||
        std::string("fiub").find(t[1]) == std::string::npos)
      return;
    out[key] = io::parse_npy(d.data(), d.size(), where);
  });
  return out;
}

}  // namespace

std::vector<std::string> smpl_family_joint_names(int J) {
  static const char* kBody[22] = {"pelvis",     "left_hip",      "right_hip",      "spine1",      "left_knee",
                                  "right_knee", "spine2",        "left_ankle",     "right_ankle", "spine3",
                                  "left_foot",  "right_foot",    "neck",           "left_collar", "right_collar",
                                  "head",       "left_shoulder", "right_shoulder", "left_elbow",  "right_elbow",
                                  "left_wrist", "right_wrist"};
  static const char* kFingers[5] = {"index", "middle", "pinky", "ring", "thumb"};
  std::vector<std::string> n(kBody, kBody + 22);
  auto hand = [&](const std::string& side) {
    for (const char* f : kFingers)
      for (int k = 1; k <= 3; ++k) n.push_back(side + "_" + f + std::to_string(k));
  };
  if (J == 24) {
    n.push_back("left_hand");
    n.push_back("right_hand");
  } else if (J == 52) {
    hand("left");
    hand("right");
  } else if (J == 55) {
    n.push_back("jaw");
    n.push_back("left_eye_smplhf");
    n.push_back("right_eye_smplhf");
    hand("left");
    hand("right");
  }
  n.resize(std::max(J, 0));
  for (int j = 22; j < J; ++j)
    if (n[j].empty()) n[j] = "joint_" + std::to_string(j);
  if (J < 22 || (J != 24 && J != 52 && J != 55))
    for (int j = 0; j < J; ++j) n[j] = "joint_" + std::to_string(j);
  return n;
}

void merge_joints(BodyModel& m, int keep) {
  const int J = m.num_joints, V = m.num_vertices;
  require(keep >= 1 && keep <= J, ErrorCode::kInvalidArgument,
          "merge_joints: cannot keep " + std::to_string(keep) + " of " + std::to_string(J) + " joints");
  if (keep == J) return;
  // Target of each joint: itself if kept, else its nearest ancestor < keep.
  std::vector<int> target(J);
  for (int j = 0; j < J; ++j) {
    int a = j;
    while (a >= keep) a = m.parents[a];
    target[j] = a;
  }
  std::vector<float> w(static_cast<size_t>(V) * keep, 0.f);
  for (int v = 0; v < V; ++v)
    for (int j = 0; j < J; ++j)
      w[static_cast<size_t>(v) * keep + target[j]] += m.weights[static_cast<size_t>(v) * J + j];
  m.weights.swap(w);
  m.joint_regressor.resize(static_cast<size_t>(keep) * V);
  m.rest_joints.resize(static_cast<size_t>(keep) * 3);
  m.parents.resize(keep);
  m.joint_names.resize(keep);
  if (m.num_pose_basis > 0) {
    m.posedirs = truncate_dirs(m.posedirs, static_cast<size_t>(V) * 3, m.num_pose_basis, 9 * (keep - 1));
    m.num_pose_basis = 9 * (keep - 1);
  }
  m.num_joints = keep;
}

BodyModel load_smpl_npz(const std::string& path, const SmplLoadOptions& opt) {
  const Arrays arrays = read_numeric_npz(path);
  const Reader r{path, arrays};
  BodyModel m;

  // Template and faces.
  const io::NpyArray& vt = r.get("v_template");
  if (vt.shape.size() != 2 || vt.shape[1] != 3 || vt.shape[0] == 0) r.bad_shape("v_template", "(V, 3)");
  const size_t V = vt.shape[0];
  m.vertices = r.floats("v_template");
  m.num_vertices = static_cast<int>(V);
  m.faces = r.triangles("f", V, "(vertices of 'v_template')");

  // Kinematic tree from kintree_table row 0.
  const io::NpyArray& kt = r.get("kintree_table");
  if (kt.shape.size() != 2 || kt.shape[0] != 2 || kt.shape[1] == 0) r.bad_shape("kintree_table", "(2, J)");
  const size_t J = kt.shape[1];
  const std::vector<int64_t> tree = r.ints("kintree_table");
  m.num_joints = static_cast<int>(J);
  m.parents.resize(J);
  for (size_t j = 0; j < J; ++j) {
    const int64_t p = tree[j];
    m.parents[j] = (p < 0 || p >= static_cast<int64_t>(J)) ? -1 : static_cast<int>(p);
    if (j == 0 && m.parents[0] != -1)
      fail(ErrorCode::kFormat, r.where("kintree_table") + ": joint 0 must be the root (parent -1 or " +
                                   "4294967295), got " + std::to_string(p));
    if (j > 0 && (m.parents[j] < 0 || m.parents[j] >= static_cast<int>(j)))
      fail(ErrorCode::kFormat, r.where("kintree_table") + ": joint " + std::to_string(j) + " has parent " +
                                   std::to_string(p) + "; parents must come before their children, one root");
  }
  m.name = J == 24 ? "smpl" : J == 52 ? "smplh" : J == 55 ? "smplx" : "lbs";
  m.joint_names = smpl_family_joint_names(static_cast<int>(J));

  // Skinning weights, renormalised.
  const io::NpyArray& wa = r.get("weights");
  if (wa.shape.size() != 2 || wa.shape[0] != V || wa.shape[1] != J)
    r.bad_shape("weights", "(V=" + std::to_string(V) + ", J=" + std::to_string(J) + ")");
  m.weights = r.floats("weights");
  for (size_t v = 0; v < V; ++v) {
    double s = 0;
    for (size_t j = 0; j < J; ++j) {
      if (m.weights[v * J + j] < 0)
        fail(ErrorCode::kInvalidValue, r.where("weights") + ": negative weight at vertex " + std::to_string(v));
      s += m.weights[v * J + j];
    }
    if (std::fabs(s - 1.0) > 1e-3)
      fail(ErrorCode::kInvalidValue, r.where("weights") + ": vertex " + std::to_string(v) + " weights sum to " +
                                         std::to_string(s) + ", expected 1");
    for (size_t j = 0; j < J; ++j) m.weights[v * J + j] = static_cast<float>(m.weights[v * J + j] / s);
  }

  // Joint regressor and rest joints.
  m.joint_regressor = read_regressor(r, J, V);
  m.rest_joints.assign(J * 3, 0.f);
  for (size_t j = 0; j < J; ++j) {
    double acc[3] = {0, 0, 0};
    for (size_t v = 0; v < V; ++v) {
      const float w = m.joint_regressor[j * V + v];
      if (w != 0.f)
        for (int k = 0; k < 3; ++k) acc[k] += static_cast<double>(w) * m.vertices[v * 3 + k];
    }
    for (int k = 0; k < 3; ++k) m.rest_joints[j * 3 + k] = static_cast<float>(acc[k]);
  }

  // Shape blend shapes (SMPL-X: drop the expression directions).
  if (r.has("shapedirs")) {
    size_t S = 0;
    std::vector<float> d = read_dirs(r, "shapedirs", V, &S, false);
    size_t keep = S;
    if (m.name == "smplx" && S == 400) keep = 300;
    if (m.name == "smplx" && S == 20) keep = 10;
    if (opt.max_betas >= 0) keep = std::min(keep, static_cast<size_t>(opt.max_betas));
    m.shapedirs = keep == S ? std::move(d) : truncate_dirs(d, V * 3, S, keep);
    m.num_shape = static_cast<int>(keep);
  }
  // Pose blend shapes.
  if (r.has("posedirs")) {
    size_t P = 0;
    m.posedirs = read_dirs(r, "posedirs", V, &P, true);
    if (P != 9 * (J - 1))
      fail(ErrorCode::kFormat, r.where("posedirs") + ": " + std::to_string(P) +
                                   " pose directions, expected 9*(J-1) = " + std::to_string(9 * (J - 1)));
    m.num_pose_basis = static_cast<int>(P);
  }

  // UV atlas: vt/ft in the file, else the .obj.
  if (r.has("vt") || r.has("ft")) {
    const io::NpyArray& uv = r.get("vt");
    if (uv.shape.size() != 2 || uv.shape[1] != 2 || uv.shape[0] == 0) r.bad_shape("vt", "(T, 2)");
    m.uvs = r.floats("vt");
    m.uv_faces = r.triangles("ft", uv.shape[0], "(rows of 'vt')");
    if (m.uv_faces.size() != m.faces.size())
      fail(ErrorCode::kFormat, r.where("ft") + ": " + std::to_string(m.uv_faces.size() / 3) + " faces but 'f' has " +
                                   std::to_string(m.faces.size() / 3));
  } else if (!opt.uv_obj.empty()) {
    const io::ObjMesh obj = io::read_obj(opt.uv_obj);
    require(!obj.vt.empty() && !obj.ft.empty(), ErrorCode::kFormat, opt.uv_obj + ": no vt/ft (texture coordinates)");
    require(obj.f == m.faces, ErrorCode::kFormat,
            opt.uv_obj + ": its faces differ from " + path + " entry 'f' (" + std::to_string(obj.num_faces()) + " vs " +
                std::to_string(m.num_faces()) + " faces); the UV .obj must share the model's topology");
    m.uvs = obj.vt;
    m.uv_faces = obj.ft;
  }

  // SMPL-X / SMPL+H (or a requested merge): keep the body joints.
  const int keep = opt.keep_joints < 0 ? (m.name == "smplx" || m.name == "smplh" ? 22 : 0) : opt.keep_joints;
  if (keep > 0 && keep < m.num_joints) {
    merge_joints(m, keep);
  } else if (keep > m.num_joints) {
    fail(ErrorCode::kInvalidArgument, path + ": keep_joints = " + std::to_string(keep) + " but the model has " +
                                          std::to_string(m.num_joints) + " joints");
  }
  return m;
}

}  // namespace skirt::body
