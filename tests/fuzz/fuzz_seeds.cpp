// fuzz_seeds.cpp: writes the seed corpora of the fuzz targets (one folder per target under the given
// folder) with skirt's own writers, so the seeds are exactly what skirt writes: fuzz_seeds <out>.
#include <sys/stat.h>

#include <cstdio>
#include <fstream>
#include <iterator>

#include "base/container.hpp"
#include "base/fsutil.hpp"
#include "body/retarget.hpp"
#include "field/field_file.hpp"
#include "fuzz_dataset_frames.hpp"
#include "io/npy.hpp"
#include "io/obj.hpp"
#include "io/ply.hpp"
#include "io/png.hpp"
#include "model/avatar.hpp"
#include "model/config.hpp"

namespace {

using skirt::io::make_npy;
using skirt::io::NpyArray;
std::string out_root;

std::string dir(const std::string& target) {
  const std::string d = out_root + "/" + target;
  skirt::make_dirs(d);
  return d;
}

void put_text(const std::string& target, const std::string& name, const std::string& text) {
  skirt::write_file_atomic(dir(target) + "/" + name, text);
}

// Copies a written file into a seed with the fix-up byte (fuzz_common.hpp) in front.
void put_binfile_seed(const std::string& target, const std::string& name, const std::string& file) {
  const auto bytes = skirt::read_file(file);
  std::string s(1, '\x01');
  s.append(bytes.begin(), bytes.end());
  put_text(target, name, s);
  std::remove(file.c_str());
}

const char* kBvh =
    "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation "
    "Yrotation\n  JOINT Chest\n  {\n    OFFSET 0 5.2 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n    {\n      OFFSET 0 4 0\n    }\n  }\n  JOINT LeftHip\n  {\n    OFFSET 3 0 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -8 0\n    }\n  }\n}\n"
    "MOTION\nFrames: 2\nFrame Time: 0.033333\n0 35 0 0 0 0 10 0 0 -5 0 0\n1 35.5 0 5 0 0 12 0 1 -6 0 0\n";

void npy_and_npz() {
  const std::map<std::string, NpyArray> arrays = {
      {"f32", make_npy(std::vector<float>{1.f, 2.f, 3.f, 4.f, 5.f, 6.f}, {2, 3})},
      {"f64", make_npy(std::vector<double>{1.5, -2.5}, {2})},
      {"i32", make_npy(std::vector<int32_t>{1, -2, 3}, {3})},
      {"i64", make_npy(std::vector<int64_t>{7}, {})},
      {"u8", make_npy(std::vector<uint8_t>{1, 0, 255}, {3, 1})}};
  for (const auto& [k, a] : arrays) {
    const auto b = skirt::io::serialize_npy(a);
    put_text("npy", k + ".npy", std::string(b.begin(), b.end()));
  }
  skirt::io::write_npz(dir("npz") + "/stored.npz", arrays, false);
  skirt::io::write_npz(dir("npz") + "/deflated.npz", arrays, true);
}

void meshes() {
  skirt::io::PlyData p;
  p.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.normals = {0, 0, 1, 0, 0, 1, 0, 0, 1, 1, 0, 0};
  p.faces = {0, 1, 2, 0, 2, 3};
  p.colors = {255, 0, 0, 0, 255, 0, 0, 0, 255, 9, 9, 9};
  skirt::io::write_ply(dir("ply") + "/ascii.ply", p, skirt::io::PlyFormat::kAscii);
  skirt::io::write_ply(dir("ply") + "/le.ply", p, skirt::io::PlyFormat::kBinaryLE);
  p.colors.clear();
  skirt::io::write_ply(dir("ply") + "/be.ply", p, skirt::io::PlyFormat::kBinaryBE);
  skirt::io::ObjMesh m;
  m.v = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.vt = {0, 0, 1, 0, 0, 1, 1, 1};
  m.vn = {0, 0, 1};
  m.f = {0, 1, 2, 0, 2, 3};
  m.ft = {0, 1, 2, 0, 2, 3};
  m.fn = {0, 0, 0, 0, 0, -1};
  skirt::io::write_obj(dir("obj") + "/mesh.obj", m);
  put_text("obj", "polygons.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1\nvt 0 0\nf 1/1 2/1 3/1 4/1\nf -1 -2 -3\n");
  put_text("bvh", "clip.bvh", kBvh);
  put_text(
      "tuning", "tuned.json",
      R"({"format": "skirt-tuning-v1", "device": "fuzz-device", "platform": "p", "driver": "1", )"
      R"("kernels": {"Xgemm": {"KWG": 16, "MWG": 64, "VWM": 8}, "GemmRoutine": {"XGEMM_MIN_INDIRECT_SIZE": 200}}})");
  skirt::io::write_png(dir("png") + "/rgb.png", 2, 2, 3, std::vector<unsigned char>(12, 200));
  skirt::io::write_png(dir("png") + "/rgba.png", 3, 1, 4, std::vector<unsigned char>(12, 7));
}

void configs_and_binfiles() {
  const auto cfg = skirt::model::make_config("quick");
  put_text("config", "quick.json", skirt::model::to_json(cfg).dump(1));
  put_text("config", "overrides.json", "{\"fine\": {\"unet_nf\": 8}, // comment\n \"optim\": {\"lr\": 1e-3}}");
  skirt::model::Avatar a;
  a.config = cfg;
  a.body_spec = {{"kind", "procedural"}, {"height", 1.7}, {"betas", {0.1, -0.2}}};
  a.params = {0.1f, 0.2f, 0.3f};
  a.state = {1.f};
  a.coarse_points = {0, 0, 0, 1, 1, 1};
  a.query_face = {0, 1};
  a.query_bary = {0.2f, 0.3f, 0.5f, 1.f, 0.f, 0.f};
  a.meta = {{"epochs", 2}};
  const std::string tmp = out_root + "/tmp.bin";
  a.save(tmp);
  put_binfile_seed("avatar", "avatar.skirt", tmp);
  a.body_spec = {{"kind", "npz"}, {"path", "model.npz"}, {"sha256", "00"}};
  a.coarse_params = {1.f, 2.f};
  a.coarse_state = {3.f};
  a.save(tmp);
  put_binfile_seed("avatar", "avatar_npz.skirt", tmp);
  // Two outfits (the optional outfit sections: list, codes, coarse points, field weights).
  a.code_layout = {1, 2, 0, 1};
  a.outfits = {{"dress", {0.2f, 0.3f}, {1.f}, a.coarse_points, {}},
               {"skirt", {0.4f, 0.5f}, {2.f}, a.coarse_points, {}}};
  a.save(tmp);
  put_binfile_seed("avatar", "avatar_outfits.skirt", tmp);
  a.outfits.clear();
  skirt::BinWriter w;
  w.add("config_hash", std::string("abc"));
  w.add("meta", std::vector<int>{3, 120});
  w.add("params", std::vector<float>{1.f, 2.f});
  w.add("state", std::vector<float>{});
  w.add("adam", std::vector<float>{0.5f, 0.25f, 0.f, 0.f});
  w.add("history", std::string("[{\"epoch\": 1, \"loss\": 0.5}]"));
  const char magic[8] = {'S', 'K', 'I', 'R', 'T', 'C', 'K', 'P'};
  w.save(tmp, magic, 1);
  put_binfile_seed("checkpoint", "fine.ckpt", tmp);
  skirt::field::FieldFile f;
  f.grid.n = {3, 2, 2};
  f.num_joints = 2;
  f.key = std::string(64, 'a');
  f.weights.assign(2 * 12, 0.5f);
  skirt::field::write_field_file(tmp, f);
  put_binfile_seed("field", "field.bin", tmp);
}

void datasets() {
  skirt::synth::SubjectInfo info;
  info.body_params = {{"height", 1.7}, {"target_vertices", 3000}};
  info.motion["train"] = "procedural";
  skirt::synth::DatasetWriter w(out_root + "/tmp-dataset", info);
  w.add("train", skirt_fuzz::tiny_frame());
  w.add("test", skirt_fuzz::tiny_frame());
  w.finish();
  const auto s = skirt::read_file(out_root + "/tmp-dataset/subject.json");
  put_text("subject", "subject.json", std::string(s.begin(), s.end()));
  std::system(("rm -rf '" + out_root + "/tmp-dataset'").c_str());
  const auto fr = skirt_fuzz::tiny_frame();
  std::map<std::string, NpyArray> r = {{"scan_pc", make_npy(fr.points, {3, 3})},
                                       {"scan_n", make_npy(fr.normals, {3, 3})},
                                       {"pose", make_npy(fr.poses, {72})},
                                       {"transl", make_npy(fr.trans, {3})},
                                       {"betas", make_npy(std::vector<float>{0.1f, 0.2f}, {2})}};
  skirt::io::write_npz(dir("resynth") + "/pose.npz", r, true);
  r.erase("pose");
  r["body_pose"] = make_npy(std::vector<float>(69, 0.1f), {69});
  r["global_orient"] = make_npy(std::vector<float>{0.f, 0.5f, 0.f}, {3});
  r["subj_body_v"] = make_npy(fr.points, {3, 3});
  skirt::io::write_npz(dir("resynth") + "/body_pose.npz", r, false);
  skirt::body::PoseSequence q;
  q.frames = 2, q.joints = 3, q.frame_time = 1.f / 30;
  q.poses = {0, 0, 0, 0.1f, 0, 0, 0, 0.2f, 0, 0, 0, 0, 0.1f, 0, 0, 0, 0.3f, 0};
  q.trans = {0, 0, 0, 0, 0.01f, 0};
  q.parents = {-1, 0, 1};
  skirt::body::write_pose_sequence(dir("motion") + "/poses.npz", q);
}

// A 4-vertex, 2-joint LBS body in SMPL's file layout: dense, and with a sparse regressor and blend shapes.
void smpl_models() {
  std::map<std::string, NpyArray> m = {
      {"v_template", make_npy(std::vector<float>{0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1}, {4, 3})},
      {"f", make_npy(std::vector<int32_t>{0, 1, 2, 0, 2, 3}, {2, 3})},
      {"weights", make_npy(std::vector<float>{1, 0, 1, 0, 0.5f, 0.5f, 0, 1}, {4, 2})},
      {"kintree_table", make_npy(std::vector<int64_t>{4294967295ll, 0, 0, 1}, {2, 2})},
      {"J_regressor", make_npy(std::vector<double>{0.5, 0.5, 0, 0, 0, 0, 0.5, 0.5}, {2, 4})}};
  skirt::io::write_npz(dir("smpl") + "/dense.npz", m, false);
  m.erase("J_regressor");
  m["J_regressor_data"] = make_npy(std::vector<double>{0.5, 0.5, 0.5, 0.5}, {4});
  m["J_regressor_indices"] = make_npy(std::vector<int32_t>{0, 1, 2, 3}, {4});
  m["J_regressor_indptr"] = make_npy(std::vector<int32_t>{0, 2, 4}, {3});
  m["J_regressor_shape"] = make_npy(std::vector<int64_t>{2, 4}, {2});
  m["shapedirs"] = make_npy(std::vector<float>(4 * 3 * 2, 0.01f), {4, 3, 2});
  m["posedirs"] = make_npy(std::vector<float>(4 * 3 * 9, 0.001f), {4, 3, 9});
  m["vt"] = make_npy(std::vector<float>{0, 0, 1, 0, 0, 1, 1, 1}, {4, 2});
  m["ft"] = make_npy(std::vector<int32_t>{0, 1, 2, 0, 2, 3}, {2, 3});
  skirt::io::write_npz(dir("smpl") + "/sparse.npz", m, true);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds <out-folder>\n");
    return 2;
  }
  out_root = argv[1];
  try {
    skirt::make_dirs(out_root);
    npy_and_npz();
    meshes();
    configs_and_binfiles();
    datasets();
    smpl_models();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
