// test_body_smpl.cpp: the SMPL-family .npz loader (lib/body/smpl_loader.hpp) on synthetic files written
// with the io npz writer from the synthetic chain body (never real SMPL data): dense and sparse (CSC/CSR)
// regressors, float64/Fortran order, posedirs layouts, UVs from vt/ft or an .obj, SMPL-X-style 55 -> 22
// merging, and malformed files rejected with messages naming the file and entry.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>

#include "base/error.hpp"
#include "body/posing.hpp"
#include "body/smpl_loader.hpp"
#include "io/npy.hpp"
#include "io/obj.hpp"
#include "io/zip.hpp"
#include "test_body_chain.hpp"
#include "test_support.hpp"

namespace skirt::body {
namespace {

using Arrays = std::map<std::string, io::NpyArray>;
using io::make_npy;

std::vector<int32_t> to_i32(const std::vector<int>& v) { return std::vector<int32_t>(v.begin(), v.end()); }

// The chain body as an SMPL-style npz (posedirs as (V, 3, P), dense regressor, vt/ft present).
Arrays chain_arrays(const BodyModel& m) {
  const size_t V = m.num_vertices, J = m.num_joints;
  Arrays a;
  a["v_template"] = make_npy(m.vertices, {V, 3});
  a["f"] = make_npy(to_i32(m.faces), {m.faces.size() / 3, 3});
  a["weights"] = make_npy(m.weights, {V, J});
  std::vector<int64_t> kt(2 * J);
  for (size_t j = 0; j < J; ++j) {
    kt[j] = j == 0 ? 4294967295LL : m.parents[j];
    kt[J + j] = static_cast<int64_t>(j);
  }
  a["kintree_table"] = make_npy(kt, {2, J});
  a["J_regressor"] = make_npy(m.joint_regressor, {J, V});
  a["shapedirs"] = make_npy(m.shapedirs, {V, 3, static_cast<size_t>(m.num_shape)});
  a["posedirs"] = make_npy(m.posedirs, {V, 3, static_cast<size_t>(m.num_pose_basis)});
  a["vt"] = make_npy(m.uvs, {m.uvs.size() / 2, 2});
  a["ft"] = make_npy(to_i32(m.uv_faces), {m.uv_faces.size() / 3, 3});
  return a;
}

std::string write(const Arrays& a, const std::string& name, bool compress = true) {
  const std::string path = test::temp_dir() + "/" + name;
  io::write_npz(path, a, compress);
  return path;
}

void expect_same_model(const BodyModel& got, const BodyModel& want) {
  EXPECT_EQ(got.num_vertices, want.num_vertices);
  EXPECT_EQ(got.num_joints, want.num_joints);
  EXPECT_EQ(got.faces, want.faces);
  EXPECT_EQ(got.parents, want.parents);
  EXPECT_EQ(got.uv_faces, want.uv_faces);
  EXPECT_EQ(got.num_shape, want.num_shape);
  EXPECT_EQ(got.num_pose_basis, want.num_pose_basis);
  auto near = [](const std::vector<float>& a, const std::vector<float>& b, const char* what) {
    ASSERT_EQ(a.size(), b.size()) << what;
    for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], 1e-6) << what << " " << i;
  };
  near(got.vertices, want.vertices, "vertices");
  near(got.weights, want.weights, "weights");
  near(got.joint_regressor, want.joint_regressor, "J_regressor");
  near(got.rest_joints, want.rest_joints, "rest_joints");
  near(got.shapedirs, want.shapedirs, "shapedirs");
  near(got.posedirs, want.posedirs, "posedirs");
  near(got.uvs, want.uvs, "uvs");
}

TEST(BodySmpl, DenseNpzRoundTripsAndPosesIdentically) {
  const BodyModel m = test::make_chain_body();
  const BodyModel got = load_smpl_npz(write(chain_arrays(m), "dense.npz"));
  expect_same_model(got, m);
  EXPECT_EQ(got.name, "lbs");
  EXPECT_EQ(got.joint_names[3], "joint_3");
  PoseBatch b;
  b.frames = 2;
  b.poses = test::random_floats(2 * 4 * 3, 9, -0.6f, 0.6f);
  b.betas = {0.3f, 0.7f};
  const PosedMeshes p0 = pose_cpu(m, b), p1 = pose_cpu(got, b);
  for (size_t i = 0; i < p0.vertices.size(); ++i) ASSERT_NEAR(p0.vertices[i], p1.vertices[i], 1e-6);
}

TEST(BodySmpl, SparseRegressorCscAndCsrFloat64FortranAndTransposedPosedirs) {
  const BodyModel m = test::make_chain_body();
  const size_t V = m.num_vertices, J = m.num_joints, P = m.num_pose_basis;
  for (bool csc : {true, false}) {
    Arrays a = chain_arrays(m);
    a.erase("J_regressor");
    std::vector<double> data;
    std::vector<int32_t> indices, indptr{0};
    const size_t outer = csc ? V : J, inner = csc ? J : V;
    for (size_t o = 0; o < outer; ++o) {
      for (size_t i = 0; i < inner; ++i) {
        const float w = csc ? m.joint_regressor[i * V + o] : m.joint_regressor[o * V + i];
        if (w == 0.f) continue;
        data.push_back(w);
        indices.push_back(static_cast<int32_t>(i));
      }
      indptr.push_back(static_cast<int32_t>(data.size()));
    }
    a["J_regressor_data"] = make_npy(data, {data.size()});
    a["J_regressor_indices"] = make_npy(indices, {indices.size()});
    a["J_regressor_indptr"] = make_npy(indptr, {indptr.size()});
    a["J_regressor_shape"] = make_npy(std::vector<int64_t>{static_cast<int64_t>(J), static_cast<int64_t>(V)}, {2});
    // v_template as float64 in Fortran order.
    std::vector<double> vf(V * 3);
    for (size_t v = 0; v < V; ++v)
      for (int k = 0; k < 3; ++k) vf[k * V + v] = m.vertices[v * 3 + k];
    a["v_template"] = make_npy(vf, {V, 3});
    a["v_template"].fortran_order = true;
    // posedirs as smplx keeps them internally: (P, V*3).
    std::vector<float> pt(P * V * 3);
    for (size_t i = 0; i < V * 3; ++i)
      for (size_t p = 0; p < P; ++p) pt[p * V * 3 + i] = m.posedirs[i * P + p];
    a["posedirs"] = make_npy(pt, {P, V * 3});
    const BodyModel got = load_smpl_npz(write(a, csc ? "csc.npz" : "csr.npz", !csc));
    expect_same_model(got, m);
  }
}

TEST(BodySmpl, UvAtlasFromSeparateObj) {
  const BodyModel m = test::make_chain_body();
  Arrays a = chain_arrays(m);
  a.erase("vt");
  a.erase("ft");
  const std::string npz = write(a, "nouv.npz");
  EXPECT_TRUE(load_smpl_npz(npz).uvs.empty());
  io::ObjMesh obj;
  obj.v = m.vertices;
  obj.f = m.faces;
  obj.vt = m.uvs;
  obj.ft = m.uv_faces;
  const std::string objp = test::temp_dir() + "/uv.obj";
  io::write_obj(objp, obj);
  SmplLoadOptions opt;
  opt.uv_obj = objp;
  expect_same_model(load_smpl_npz(npz, opt), m);
  // An .obj with another topology is refused.
  obj.f[0] = obj.f[1];
  io::write_obj(objp, obj);
  try {
    load_smpl_npz(npz, opt);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kFormat);
    EXPECT_NE(std::string(e.what()).find("faces differ"), std::string::npos) << e.what();
  }
}

// A synthetic SMPL-X-shaped file: 55 joints with the SMPL-X tree layout (body 0-21, jaw/eyes under the
// head, three-joint fingers under the wrists), random weights over all 55, 400 shape dirs, 486 pose dirs.
TEST(BodySmpl, SmplxStyleFileMergesTo22Joints) {
  const BodyModel chain = test::make_chain_body();
  const size_t V = chain.num_vertices, J = 55;
  std::vector<int64_t> parents = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15, 15};
  for (int side = 0; side < 2; ++side)
    for (int finger = 0; finger < 5; ++finger)
      for (int k = 0; k < 3; ++k) parents.push_back(k == 0 ? 20 + side : static_cast<int64_t>(parents.size()) - 1);
  ASSERT_EQ(parents.size(), J);
  Arrays a = chain_arrays(chain);
  std::vector<int64_t> kt(2 * J);
  for (size_t j = 0; j < J; ++j) kt[j] = parents[j], kt[J + j] = static_cast<int64_t>(j);
  a["kintree_table"] = make_npy(kt, {2, J});
  std::vector<float> w = test::random_floats(V * J, 5, 0.f, 1.f);
  for (size_t v = 0; v < V; ++v) {
    float s = 0;
    for (size_t j = 0; j < J; ++j) s += w[v * J + j];
    for (size_t j = 0; j < J; ++j) w[v * J + j] /= s;
  }
  a["weights"] = make_npy(w, {V, J});
  std::vector<float> reg = test::random_floats(J * V, 6, 0.f, 1.f / V);
  a["J_regressor"] = make_npy(reg, {J, V});
  const std::vector<float> sd = test::random_floats(V * 3 * 400, 7), pd = test::random_floats(V * 3 * 486, 8);
  a["shapedirs"] = make_npy(sd, {V, 3, 400});
  a["posedirs"] = make_npy(pd, {V, 3, 486});
  const BodyModel m = load_smpl_npz(write(a, "smplx_like.npz"));
  EXPECT_EQ(m.name, "smplx");
  ASSERT_EQ(m.num_joints, 22);
  EXPECT_EQ(m.num_shape, 300);
  EXPECT_EQ(m.num_pose_basis, 189);
  EXPECT_EQ(m.joint_names[15], "head");
  EXPECT_EQ(m.joint_names[21], "right_wrist");
  EXPECT_EQ(std::vector<int>(m.parents.begin(), m.parents.end()),
            std::vector<int>(parents.begin(), parents.begin() + 22));
  for (size_t v = 0; v < V; v += 13) {
    float s = 0;
    for (int j = 0; j < 22; ++j) s += m.weights[v * 22 + j];
    EXPECT_NEAR(s, 1.f, 1e-5);
    float head = w[v * J + 15] + w[v * J + 22] + w[v * J + 23] + w[v * J + 24], lw = w[v * J + 20], rw = w[v * J + 21];
    for (int j = 25; j < 40; ++j) lw += w[v * J + j];
    for (int j = 40; j < 55; ++j) rw += w[v * J + j];
    EXPECT_NEAR(m.weights[v * 22 + 15], head, 1e-5);
    EXPECT_NEAR(m.weights[v * 22 + 20], lw, 1e-5);
    EXPECT_NEAR(m.weights[v * 22 + 21], rw, 1e-5);
    EXPECT_NEAR(m.weights[v * 22 + 3], w[v * J + 3], 1e-6);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(m.shapedirs[(v * 3 + k) * 300 + 299], sd[(v * 3 + k) * 400 + 299]);
      EXPECT_EQ(m.posedirs[(v * 3 + k) * 189 + 188], pd[(v * 3 + k) * 486 + 188]);
    }
  }
  EXPECT_EQ(m.joint_regressor.size(), 22 * V);
  EXPECT_EQ(m.joint_regressor[21 * V + 7], reg[21 * V + 7]);
  // An SMPL+H-shaped file (52 joints: fingers 22-51 under the wrists) merges to 22 as well.
  {
    std::vector<int64_t> ph(parents.begin(), parents.begin() + 22);
    for (int side = 0; side < 2; ++side)
      for (int finger = 0; finger < 5; ++finger)
        for (int k = 0; k < 3; ++k) ph.push_back(k == 0 ? 20 + side : static_cast<int64_t>(ph.size()) - 1);
    const size_t JH = ph.size();
    ASSERT_EQ(JH, 52u);
    Arrays h = chain_arrays(chain);
    std::vector<int64_t> kth(2 * JH);
    for (size_t j = 0; j < JH; ++j) kth[j] = ph[j], kth[JH + j] = static_cast<int64_t>(j);
    h["kintree_table"] = make_npy(kth, {2, JH});
    std::vector<float> wh(V * JH, 0.f);
    for (size_t v = 0; v < V; ++v) wh[v * JH + 3] = 0.5f, wh[v * JH + 22 + v % 30] = 0.5f;
    h["weights"] = make_npy(wh, {V, JH});
    h["J_regressor"] = make_npy(std::vector<float>(JH * V, 1.f / V), {JH, V});
    h["posedirs"] = make_npy(std::vector<float>(V * 3 * 459, 0.f), {V, 3, 459});
    const BodyModel mh = load_smpl_npz(write(h, "smplh_like.npz"));
    EXPECT_EQ(mh.name, "smplh");
    ASSERT_EQ(mh.num_joints, 22);
    EXPECT_EQ(mh.num_pose_basis, 189);
    for (size_t v = 0; v < V; ++v) {
      EXPECT_FLOAT_EQ(mh.weights[v * 22 + 3], 0.5f);
      EXPECT_FLOAT_EQ(mh.weights[v * 22 + (v % 30 < 15 ? 20 : 21)], 0.5f);
    }
  }
  // keep_joints = 0 keeps all 55.
  SmplLoadOptions all;
  all.keep_joints = 0;
  EXPECT_EQ(load_smpl_npz(write(a, "smplx_all.npz"), all).num_joints, 55);
}

// A raw .npy blob of a 0-d string array (descr e.g. '<U3' or '|S3'), as numpy writes str values.
std::vector<unsigned char> string_npy(const std::string& descr, const std::string& payload) {
  std::string hdr = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (), }";
  while ((10 + hdr.size() + 1) % 64) hdr += ' ';
  hdr += '\n';
  std::string blob = "\x93NUMPY";
  blob += '\x01';
  blob += '\0';
  blob += static_cast<char>(hdr.size() & 255);
  blob += static_cast<char>(hdr.size() >> 8);
  blob += hdr + payload;
  return std::vector<unsigned char>(blob.begin(), blob.end());
}

TEST(BodySmpl, StringEntriesAreSkipped) {
  const BodyModel m = test::make_chain_body();
  std::vector<io::ZipEntry> entries;
  for (const auto& kv : chain_arrays(m)) entries.push_back({kv.first + ".npy", io::serialize_npy(kv.second)});
  entries.push_back({"bs_style.npy", string_npy("<U3", std::string("l\0\0\0b\0\0\0s\0\0\0", 12))});
  entries.push_back({"J_regressor_format.npy", string_npy("|S3", "csr")});
  const std::string path = test::temp_dir() + "/strings.npz";
  const std::vector<unsigned char> zip = io::write_zip(entries, true);
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(zip.data()), zip.size());
  expect_same_model(load_smpl_npz(path), m);
}

struct Broken {
  const char* what;
  std::function<void(Arrays&)> edit;
  ErrorCode code;
  const char* message;  // must appear in the error text (after the file name)
};

TEST(BodySmpl, MalformedFilesAreRejectedWithClearMessages) {
  const BodyModel m = test::make_chain_body();
  const std::vector<Broken> cases = {
      {"no template", [](Arrays& a) { a.erase("v_template"); }, ErrorCode::kFormat, "missing entry 'v_template'"},
      {"no weights", [](Arrays& a) { a.erase("weights"); }, ErrorCode::kFormat, "missing entry 'weights'"},
      {"weights shape",
       [&](Arrays& a) {
         a["weights"] = make_npy(std::vector<float>(12, 0.25f), {3, 4});
       },
       ErrorCode::kFormat, "entry 'weights': shape (3, 4), expected (V=600, J=4)"},
      {"weights sum",
       [&](Arrays& a) {
         std::vector<float> w = m.weights;
         w[1] += 0.5f;
         a["weights"] = make_npy(w, {600, 4});
       },
       ErrorCode::kInvalidValue, "entry 'weights': vertex 0 weights sum to"},
      {"face index",
       [&](Arrays& a) {
         a["f"] = make_npy(std::vector<int32_t>{0, 1, 600}, {1, 3});
       },
       ErrorCode::kInvalidValue, "entry 'f': index 600"},
      {"faces not triangles",
       [&](Arrays& a) {
         a["f"] = make_npy(std::vector<int32_t>{0, 1, 2, 3}, {1, 4});
       },
       ErrorCode::kFormat, "entry 'f': shape (1, 4), expected (F, 3)"},
      {"NaN template",
       [&](Arrays& a) {
         std::vector<float> v = m.vertices;
         v[5] = std::nanf("");
         a["v_template"] = make_npy(v, {600, 3});
       },
       ErrorCode::kInvalidValue, "entry 'v_template': element 5 is NaN/Inf"},
      {"tree order",
       [&](Arrays& a) {
         a["kintree_table"] = make_npy(std::vector<int64_t>{-1, 2, 0, 1, 0, 1, 2, 3}, {2, 4});
       },
       ErrorCode::kFormat, "entry 'kintree_table': joint 1 has parent 2"},
      {"no regressor", [](Arrays& a) { a.erase("J_regressor"); }, ErrorCode::kFormat,
       "missing entry 'J_regressor' (dense) or 'J_regressor_data'"},
      {"sparse indptr",
       [](Arrays& a) {
         a.erase("J_regressor");
         a["J_regressor_data"] = make_npy(std::vector<float>{1.f}, {1});
         a["J_regressor_indices"] = make_npy(std::vector<int32_t>{0}, {1});
         a["J_regressor_indptr"] = make_npy(std::vector<int32_t>{0, 1, 1}, {3});
       },
       ErrorCode::kFormat, "entry 'J_regressor_indptr': 3 entries, expected V+1 = 601 (CSC) or J+1 = 5 (CSR)"},
      {"posedirs count",
       [&](Arrays& a) {
         a["posedirs"] = make_npy(std::vector<float>(600 * 3 * 18, 0.f), {600, 3, 18});
       },
       ErrorCode::kFormat, "entry 'posedirs': 18 pose directions, expected 9*(J-1) = 27"},
      {"shapedirs shape", [&](Arrays& a) { a["shapedirs"] = make_npy(std::vector<float>(10, 0.f), {10}); },
       ErrorCode::kFormat, "entry 'shapedirs': shape (10,), expected (V=600, 3, K) or (V*3, K)"},
      {"ft without vt", [](Arrays& a) { a.erase("vt"); }, ErrorCode::kFormat, "missing entry 'vt'"},
      {"float faces",
       [&](Arrays& a) {
         a["f"] = make_npy(std::vector<float>{0.5f, 1.f, 2.f}, {1, 3});
       },
       ErrorCode::kFormat, "entry 'f': expected integers"},
  };
  for (const Broken& c : cases) {
    Arrays a = chain_arrays(m);
    c.edit(a);
    const std::string path = write(a, "broken.npz");
    try {
      load_smpl_npz(path);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const Error& e) {
      const std::string msg = e.what();
      EXPECT_EQ(e.code(), c.code) << c.what << ": " << msg;
      EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << c.what << ": message does not start with the file: " << msg;
      EXPECT_NE(msg.find(c.message), std::string::npos) << c.what << ": " << msg;
    }
  }
  try {
    load_smpl_npz(test::temp_dir() + "/absent.npz");
    ADD_FAILURE() << "missing file accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::kIo) << e.what();
  }
}

}  // namespace
}  // namespace skirt::body
