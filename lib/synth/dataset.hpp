// dataset.hpp: the on-disk capture dataset (the built-in synthetic captures and users' own scans use the
// same layout), its writer, and a validating reader that also accepts ReSynth/CAPE-style .npz frames.
//
// Layout: one folder per subject-outfit
//
//   <subject>/subject.json
//   <subject>/frames/<split>/frame_%04d.ply   the scan: binary little-endian (ascii also read) PLY with
//                                             float x y z nx ny nz per vertex (unit outward normals;
//                                             rgb allowed, faces ignored), metres, y up
//   <subject>/frames/<split>/frame_%04d.npz   the body: float32 (or float64)
//       poses          [J*3]   axis-angle per joint, joint 0 = global orientation (SMPL order)
//       trans          [3]     global translation (added after posing)
//       betas          [S]     shape coefficients (S may be 0, e.g. for the procedural body)
//       body_vertices  [V, 3]  optional: the posed body
//
// <split> is "train" or "test" (test poses are not in training). subject.json (comments allowed):
//
//   {
//     "format": "skirt-dataset", "version": 1,
//     "subject": "procedural_short_skirt",
//     "body_model": {"name": "procedural", "joints": 24, "shape_coefficients": 0,
//                    "params": {"height": 1.7, "girth": 1.0, "hips": 1.0, "target_vertices": 7000}},
//     "outfit": "short_skirt",                // free text for users' own captures
//     "fps": 30, "seed": 1, "skirt_version": "0.1.0",
//     "normalized": true,                     // root orientation 0, pelvis at a common position
//     "raw_scan": false,                      // scans have scanner holes
//     "splits": {"train": ["frame_0000", ...], "test": ["frame_0000", ...]},
//     "motion": {"train": "procedural", "test": "procedural"}   // optional, informative
//   }
//
// "params", "seed", "motion", "raw_scan" and "normalized" are optional on read. Every listed frame must
// have both files; open_dataset checks all of them (keys, shapes, finite values, normals present) and
// throws skirt::Error(kFormat/kIo) naming the file and entry, e.g.
// "data/frames/train/frame_0003.npz: missing key 'poses'". Also refused: counts that are not integers
// (22.5 joints), keys of the wrong type ("params" that is not an object), a frame listed twice in a
// split, and any coordinate, pose or shape value beyond +-kMaxDatasetValue (3e38 m is not a scan).
//
// ReSynth/CAPE-style frames (SkiRT's data/resynth/<subject>/{train,test}/*.npz, CAPE sequences): one
// .npz per frame with scan_pc [N,3], scan_n [N,3], a pose (pose [J*3], or body_pose [(J-1)*3] with an
// optional global_orient [3], zero when missing), transl [3] (zero when missing), betas [S] (optional)
// and optionally subj_body_v [V,3]. open_dataset reads such a folder (with train/ and test/
// subfolders, or flat = all "train") into the same structure, so converting is optional; to convert,
// write each frame through DatasetWriter.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace skirt::synth {

// The largest magnitude of any stored value (coordinates in metres, axis-angle radians, betas).
constexpr float kMaxDatasetValue = 1000.f;

// One captured frame in memory.
struct CaptureFrame {
  std::string name;                  // "frame_0007" (or the .npz stem for ReSynth-style data)
  std::vector<float> points;         // N*3
  std::vector<float> normals;        // N*3
  std::vector<float> poses;          // J*3
  std::vector<float> trans;          // 3
  std::vector<float> betas;          // S
  std::vector<float> body_vertices;  // V*3 or empty
};

struct FrameFiles {
  std::string name;
  std::string ply;  // empty for ReSynth-style frames (points live in the .npz)
  std::string npz;
};

struct SubjectInfo {
  std::string subject = "subject";
  std::string body_model = "procedural";
  int joints = 24;
  int shape_coefficients = 0;
  nlohmann::json body_params = nlohmann::json::object();
  std::string outfit;
  float fps = 30.f;
  long long seed = 0;
  std::string skirt_version;
  bool normalized = true;
  bool raw_scan = false;
  std::map<std::string, std::string> motion;  // split -> description
};

enum class DatasetLayout { kSkirt, kResynth };

struct Dataset {
  std::string root;
  DatasetLayout layout = DatasetLayout::kSkirt;
  SubjectInfo info;
  std::map<std::string, std::vector<FrameFiles>> splits;  // "train", "test"

  int num_frames(const std::string& split) const;
};

// Opens and validates a dataset folder (skirt layout when subject.json exists, else ReSynth-style .npz
// frames). Throws kIo / kFormat with the file and entry at fault.
Dataset open_dataset(const std::string& path);

// Reads one frame (validated again). Throws kInvalidArgument for an unknown split or index.
CaptureFrame load_frame(const Dataset& dataset, const std::string& split, int index);

// Reads one ReSynth/CAPE-style .npz frame; `joints` = J expected (0 = accept any J*3 pose).
CaptureFrame read_resynth_frame(const std::string& path, int joints = 0);
// One skirt-layout frame from its two files (ff.ply, ff.npz), checked as open_dataset checks frames:
// info.joints and info.shape_coefficients give the expected sizes of poses and betas.
CaptureFrame read_frame_files(const FrameFiles& ff, const SubjectInfo& info);

// Writes a dataset folder: frames as they come, subject.json (frame lists) on finish(). Frame names
// are frame_%04d by position in the split. Throws kIo when the folder cannot be written and
// kInvalidSize for frames whose arrays do not match the subject (J, S, N*3).
class DatasetWriter {
 public:
  DatasetWriter(const std::string& root, const SubjectInfo& info);
  void add(const std::string& split, const CaptureFrame& frame);
  // Records where a split's motion came from ("procedural", "bvh:<file>") in subject.json.
  void set_motion(const std::string& split, const std::string& source) { info_.motion[split] = source; }
  void finish();  // writes subject.json atomically
  const std::string& root() const { return root_; }

 private:
  std::string root_;
  SubjectInfo info_;
  std::map<std::string, std::vector<std::string>> names_;
};

// subject.json text for `info` and frame lists (what DatasetWriter::finish writes).
nlohmann::json subject_json(const SubjectInfo& info, const std::map<std::string, std::vector<std::string>>& frames);

}  // namespace skirt::synth
