// dataset.cpp: dataset folders (layout in dataset.hpp): subject.json, per-frame PLY + NPZ, the
// validating reader and the ReSynth/CAPE-style .npz reader.
#include "synth/dataset.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <set>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "io/json_config.hpp"
#include "io/npy.hpp"
#include "io/ply.hpp"

namespace skirt::synth {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

std::string shape_text(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

const io::NpyArray& need(const std::map<std::string, io::NpyArray>& a, const std::string& key,
                         const std::string& where) {
  auto it = a.find(key);
  if (it == a.end()) fail(ErrorCode::kFormat, where + ": missing key '" + key + "'");
  return it->second;
}

// Float values of an entry with exactly `count` elements (any shape), finite. count < 0: any size
// that is a multiple of -count.
std::vector<float> floats(const io::NpyArray& a, const std::string& key, long count, const std::string& where,
                          const std::string& expected) {
  if (a.kind != 'f' && a.kind != 'i' && a.kind != 'u')
    fail(ErrorCode::kFormat, where + ": entry '" + key + "': dtype " + a.descr() + ", expected float");
  const long n = static_cast<long>(a.size());
  if ((count >= 0 && n != count) || (count < 0 && n % (-count) != 0))
    fail(ErrorCode::kFormat, where + ": entry '" + key + "': shape " + shape_text(a.shape) + ", expected " + expected);
  std::vector<float> v = a.to_float();
  for (size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i]))
      fail(ErrorCode::kFormat, where + ": entry '" + key + "': element " + std::to_string(i) + " is NaN/Inf");
    if (std::abs(v[i]) > kMaxDatasetValue)
      fail(ErrorCode::kFormat, where + ": entry '" + key + "': element " + std::to_string(i) + " is " +
                                   std::to_string(v[i]) + ", beyond +-" + std::to_string(int(kMaxDatasetValue)) +
                                   " (metres or radians)");
  }
  return v;
}

const json& key_of(const json& j, const std::string& key, const std::string& where) {
  if (!j.contains(key)) fail(ErrorCode::kFormat, where + ": missing key '" + key + "'");
  return j.at(key);
}

std::string get_string(const json& j, const std::string& key, const std::string& where) {
  return io::json_string(key_of(j, key, where), where + ": key '" + key + "'");
}

bool get_bool(const json& j, const std::string& key, const std::string& where) {
  const json& v = key_of(j, key, where);
  if (!v.is_boolean()) fail(ErrorCode::kFormat, where + ": key '" + key + "' must be true or false, got " + v.dump());
  return v.get<bool>();
}

void check_normals(const std::vector<float>& n, const std::string& where) {
  for (size_t i = 0; i + 2 < n.size(); i += 3) {
    const float l = std::sqrt(n[i] * n[i] + n[i + 1] * n[i + 1] + n[i + 2] * n[i + 2]);
    if (!(std::abs(l - 1.f) < 0.05f))
      fail(ErrorCode::kFormat,
           where + ": normal " + std::to_string(i / 3) + " is not unit length (" + std::to_string(l) + ")");
  }
}

CaptureFrame read_skirt_frame(const FrameFiles& ff, const SubjectInfo& info) {
  CaptureFrame f;
  f.name = ff.name;
  if (!fs::exists(ff.ply)) fail(ErrorCode::kIo, ff.ply + ": missing (listed in subject.json)");
  if (!fs::exists(ff.npz)) fail(ErrorCode::kIo, ff.npz + ": missing (listed in subject.json)");
  io::PlyData ply = io::read_ply(ff.ply);
  if (ply.num_points() == 0) fail(ErrorCode::kFormat, ff.ply + ": no points");
  if (ply.normals.size() != ply.positions.size()) fail(ErrorCode::kFormat, ff.ply + ": no normals (nx ny nz)");
  for (size_t i = 0; i < ply.positions.size(); ++i) {
    if (!std::isfinite(ply.positions[i]))
      fail(ErrorCode::kFormat, ff.ply + ": vertex " + std::to_string(i / 3) + " is NaN/Inf");
    if (std::abs(ply.positions[i]) > kMaxDatasetValue)
      fail(ErrorCode::kFormat, ff.ply + ": vertex " + std::to_string(i / 3) + " has coordinate " +
                                   std::to_string(ply.positions[i]) + ", beyond +-" +
                                   std::to_string(int(kMaxDatasetValue)) + " m (coordinates are metres)");
  }
  check_normals(ply.normals, ff.ply);
  f.points = std::move(ply.positions);
  f.normals = std::move(ply.normals);
  const auto a = io::read_npz(ff.npz);
  const int J = info.joints, S = info.shape_coefficients;
  f.poses = floats(need(a, "poses", ff.npz), "poses", J * 3, ff.npz,
                   "(" + std::to_string(J * 3) + ",) (J*3 with J = " + std::to_string(J) + ")");
  f.trans = floats(need(a, "trans", ff.npz), "trans", 3, ff.npz, "(3,)");
  f.betas = floats(need(a, "betas", ff.npz), "betas", S, ff.npz, "(" + std::to_string(S) + ",) (S from subject.json)");
  auto bv = a.find("body_vertices");
  if (bv != a.end()) f.body_vertices = floats(bv->second, "body_vertices", -3, ff.npz, "(V, 3)");
  return f;
}

SubjectInfo parse_subject(const json& j, const std::string& where) {
  SubjectInfo s;
  if (!j.is_object()) fail(ErrorCode::kFormat, where + ": expected a JSON object");
  const std::string format = get_string(j, "format", where);
  if (format != "skirt-dataset")
    fail(ErrorCode::kFormat, where + ": key 'format' is '" + format + "', expected 'skirt-dataset'");
  const long long version = io::json_int(key_of(j, "version", where), 1, INT32_MAX, where + ": key 'version'");
  if (version > 1)
    fail(ErrorCode::kVersion,
         where + ": dataset version " + std::to_string(version) + " is newer than this reader (1)");
  s.subject = get_string(j, "subject", where);
  const json& bm = j.contains("body_model") ? j.at("body_model") : json();
  if (!bm.is_object()) fail(ErrorCode::kFormat, where + ": missing key 'body_model' (an object)");
  const std::string bw = where + ": body_model";
  s.body_model = get_string(bm, "name", bw);
  s.joints = static_cast<int>(io::json_int(key_of(bm, "joints", bw), 1, 200, bw + ": key 'joints'"));
  s.shape_coefficients =
      static_cast<int>(io::json_int(key_of(bm, "shape_coefficients", bw), 0, 1000, bw + ": key 'shape_coefficients'"));
  if (bm.contains("params") && !bm.at("params").is_null()) {
    const json& p = bm.at("params");
    if (!p.is_object()) fail(ErrorCode::kFormat, bw + ": key 'params' must be an object, got " + p.dump());
    for (const char* k : {"height", "girth", "hips"})
      if (p.contains(k)) io::json_number(p.at(k), -1e6, 1e6, bw + ".params: key '" + k + "'");
    if (p.contains("target_vertices"))
      io::json_int(p.at("target_vertices"), 0, 10000000, bw + ".params: key 'target_vertices'");
    if (p.contains("model_path")) io::json_string(p.at("model_path"), bw + ".params: key 'model_path'");
    s.body_params = p;
  }
  s.outfit = get_string(j, "outfit", where);
  const json& fps = key_of(j, "fps", where);
  if (!fps.is_number() || !(fps.get<double>() > 0) || !(fps.get<double>() <= 1e4))
    fail(ErrorCode::kFormat, where + ": key 'fps' must be a positive number (at most 10000), got " + fps.dump());
  s.fps = fps.get<float>();
  if (j.contains("seed")) s.seed = io::json_int(j.at("seed"), INT64_MIN, INT64_MAX, where + ": key 'seed'");
  if (j.contains("skirt_version")) s.skirt_version = get_string(j, "skirt_version", where);
  if (j.contains("normalized")) s.normalized = get_bool(j, "normalized", where);
  if (j.contains("raw_scan")) s.raw_scan = get_bool(j, "raw_scan", where);
  if (j.contains("motion") && j.at("motion").is_object())
    for (auto& [k, v] : j.at("motion").items())
      if (v.is_string()) s.motion[k] = v.get<std::string>();
  return s;
}

Dataset open_skirt(const fs::path& root) {
  Dataset d;
  d.root = root.string();
  d.layout = DatasetLayout::kSkirt;
  const std::string where = (root / "subject.json").string();
  const json j = io::load_json(where);
  d.info = parse_subject(j, where);
  if (!j.contains("splits") || !j.at("splits").is_object())
    fail(ErrorCode::kFormat, where + ": missing key 'splits' (an object of frame-name lists)");
  for (auto& [split, list] : j.at("splits").items()) {
    if (split != "train" && split != "test")
      fail(ErrorCode::kFormat, where + ": splits: unknown split '" + split + "' (valid: train, test)");
    if (!list.is_array()) fail(ErrorCode::kFormat, where + ": splits." + split + ": expected a list of frame names");
    auto& files = d.splits[split];
    std::set<std::string> seen;
    for (const json& n : list) {
      if (!n.is_string()) fail(ErrorCode::kFormat, where + ": splits." + split + ": frame names must be strings");
      const std::string name = n.get<std::string>();
      if (name.empty() || name.find('/') != std::string::npos || name.find("..") != std::string::npos)
        fail(ErrorCode::kFormat, where + ": splits." + split + ": bad frame name '" + name + "'");
      if (!seen.insert(name).second)
        fail(ErrorCode::kFormat, where + ": splits." + split + ": frame '" + name + "' is listed twice");
      const fs::path base = root / "frames" / split / name;
      files.push_back({name, base.string() + ".ply", base.string() + ".npz"});
    }
  }
  if (d.splits.empty() || (d.num_frames("train") == 0 && d.num_frames("test") == 0))
    fail(ErrorCode::kFormat, where + ": splits: no frames listed");
  for (auto& [split, files] : d.splits)
    for (const FrameFiles& ff : files) read_skirt_frame(ff, d.info);
  return d;
}

Dataset open_resynth(const fs::path& root) {
  Dataset d;
  d.root = root.string();
  d.layout = DatasetLayout::kResynth;
  d.info.subject = root.filename().string();
  d.info.body_model = "unknown";
  d.info.joints = 0;
  auto list = [](const fs::path& dir) {
    std::vector<fs::path> files;
    if (fs::is_directory(dir))
      for (auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && e.path().extension() == ".npz") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
  };
  std::map<std::string, std::vector<fs::path>> found;
  for (const char* split : {"train", "test"}) {
    auto f = list(root / split);
    if (!f.empty()) found[split] = f;
  }
  if (found.empty()) {
    auto f = list(root);
    if (!f.empty()) found["train"] = f;
  }
  if (found.empty())
    fail(ErrorCode::kFormat,
         root.string() +
             ": not a dataset (no subject.json, and no ReSynth-style .npz frames in train/, test/ or "
             "the folder itself)");
  int joints = 0, shape = -1;
  for (auto& [split, files] : found)
    for (const fs::path& p : files) {
      const CaptureFrame f = read_resynth_frame(p.string(), joints);
      joints = static_cast<int>(f.poses.size() / 3);
      if (shape >= 0 && static_cast<int>(f.betas.size()) != shape)
        fail(ErrorCode::kFormat, p.string() + ": entry 'betas': " + std::to_string(f.betas.size()) +
                                     " coefficients, other frames have " + std::to_string(shape));
      shape = static_cast<int>(f.betas.size());
      d.splits[split].push_back({p.stem().string(), "", p.string()});
    }
  d.info.joints = joints;
  d.info.shape_coefficients = std::max(0, shape);
  return d;
}

}  // namespace

int Dataset::num_frames(const std::string& split) const {
  auto it = splits.find(split);
  return it == splits.end() ? 0 : static_cast<int>(it->second.size());
}

CaptureFrame read_resynth_frame(const std::string& path, int joints) {
  const auto a = io::read_npz(path);
  CaptureFrame f;
  f.name = fs::path(path).stem().string();
  f.points = floats(need(a, "scan_pc", path), "scan_pc", -3, path, "(N, 3)");
  f.normals =
      floats(need(a, "scan_n", path), "scan_n", static_cast<long>(f.points.size()), path, "(N, 3) like scan_pc");
  if (f.points.empty()) fail(ErrorCode::kFormat, path + ": entry 'scan_pc': no points");
  check_normals(f.normals, path + ": entry 'scan_n'");
  const std::string jtxt = joints > 0 ? std::to_string(joints * 3) : std::string("J*3");
  if (a.count("pose")) {
    f.poses = floats(a.at("pose"), "pose", joints > 0 ? joints * 3 : -3, path, "(" + jtxt + ",)");
  } else if (a.count("body_pose")) {
    // SMPL-X style: body joints without the root; the root comes from global_orient (0 when normalised).
    std::vector<float> root(3, 0.f);
    if (a.count("global_orient")) root = floats(a.at("global_orient"), "global_orient", 3, path, "(3,)");
    const std::vector<float> body = floats(a.at("body_pose"), "body_pose", joints > 0 ? (joints - 1) * 3 : -3, path,
                                           joints > 0 ? "(" + std::to_string((joints - 1) * 3) + ",)" : "((J-1)*3,)");
    f.poses = root;
    f.poses.insert(f.poses.end(), body.begin(), body.end());
  } else {
    fail(ErrorCode::kFormat, path + ": missing key 'pose' (or 'body_pose')");
  }
  f.trans = a.count("transl") ? floats(a.at("transl"), "transl", 3, path, "(3,)") : std::vector<float>(3, 0.f);
  if (a.count("betas")) f.betas = floats(a.at("betas"), "betas", -1, path, "(S,)");
  if (a.count("subj_body_v")) f.body_vertices = floats(a.at("subj_body_v"), "subj_body_v", -3, path, "(V, 3)");
  return f;
}

Dataset open_dataset(const std::string& path) {
  const fs::path root(path);
  if (!fs::is_directory(root)) fail(ErrorCode::kIo, path + ": not a folder");
  if (fs::exists(root / "subject.json")) return open_skirt(root);
  return open_resynth(root);
}

CaptureFrame read_frame_files(const FrameFiles& ff, const SubjectInfo& info) { return read_skirt_frame(ff, info); }

CaptureFrame load_frame(const Dataset& d, const std::string& split, int index) {
  auto it = d.splits.find(split);
  require(it != d.splits.end(), ErrorCode::kInvalidArgument, d.root + ": no split '" + split + "'");
  require(index >= 0 && index < static_cast<int>(it->second.size()), ErrorCode::kInvalidArgument,
          d.root + ": split '" + split + "' has " + std::to_string(it->second.size()) + " frames, asked for " +
              std::to_string(index));
  const FrameFiles& ff = it->second[index];
  if (d.layout == DatasetLayout::kResynth) return read_resynth_frame(ff.npz, d.info.joints);
  return read_skirt_frame(ff, d.info);
}

json subject_json(const SubjectInfo& info, const std::map<std::string, std::vector<std::string>>& frames) {
  json j;
  j["format"] = "skirt-dataset";
  j["version"] = 1;
  j["subject"] = info.subject;
  j["body_model"] = {{"name", info.body_model},
                     {"joints", info.joints},
                     {"shape_coefficients", info.shape_coefficients},
                     {"params", info.body_params}};
  j["outfit"] = info.outfit;
  j["fps"] = info.fps;
  j["seed"] = info.seed;
  j["skirt_version"] = info.skirt_version;
  j["normalized"] = info.normalized;
  j["raw_scan"] = info.raw_scan;
  j["splits"] = json::object();
  for (auto& [split, names] : frames) j["splits"][split] = names;
  if (!info.motion.empty()) j["motion"] = info.motion;
  return j;
}

DatasetWriter::DatasetWriter(const std::string& root, const SubjectInfo& info) : root_(root), info_(info) {
  if (info_.skirt_version.empty()) info_.skirt_version = SKIRT_VERSION_STRING_BUILD;
  for (const char* split : {"train", "test"})
    if (!make_dirs((fs::path(root) / "frames" / split).string()))
      fail(ErrorCode::kIo, root + ": cannot create frames/" + split);
}

void DatasetWriter::add(const std::string& split, const CaptureFrame& f) {
  require(split == "train" || split == "test", ErrorCode::kInvalidArgument,
          "DatasetWriter: split must be 'train' or 'test', got '" + split + "'");
  require(!f.points.empty() && f.points.size() % 3 == 0 && f.normals.size() == f.points.size(), ErrorCode::kInvalidSize,
          "DatasetWriter: points and normals must be non-empty N*3 arrays of equal size");
  require(static_cast<int>(f.poses.size()) == info_.joints * 3 && f.trans.size() == 3 &&
              static_cast<int>(f.betas.size()) == info_.shape_coefficients && f.body_vertices.size() % 3 == 0,
          ErrorCode::kInvalidSize, "DatasetWriter: poses must be J*3, trans 3, betas S (subject.json), body V*3");
  auto& names = names_[split];
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%04d", static_cast<int>(names.size()));
  const fs::path base = fs::path(root_) / "frames" / split / name;
  io::PlyData ply;
  ply.positions = f.points;
  ply.normals = f.normals;
  io::write_ply(base.string() + ".ply", ply, io::PlyFormat::kBinaryLE);
  std::map<std::string, io::NpyArray> a;
  a["poses"] = io::make_npy(f.poses, {f.poses.size()});
  a["trans"] = io::make_npy(f.trans, {3});
  a["betas"] = io::make_npy(f.betas, {f.betas.size()});
  if (!f.body_vertices.empty()) a["body_vertices"] = io::make_npy(f.body_vertices, {f.body_vertices.size() / 3, 3});
  io::write_npz(base.string() + ".npz", a, true);
  names.push_back(name);
}

void DatasetWriter::finish() {
  const std::string text = subject_json(info_, names_).dump(2) + "\n";
  write_file_atomic((fs::path(root_) / "subject.json").string(), text);
}

}  // namespace skirt::synth
