// synthesize.cpp: synthesize_dataset (procedural body -> SequenceSynth for train and test -> DatasetWriter).
#include "synth/synthesize.hpp"

#include <algorithm>
#include <chrono>

#include "base/error.hpp"
#include "base/fsutil.hpp"
#include "synth/dataset.hpp"

namespace skirt::synth {

SynthesizeReport synthesize_dataset(const std::string& root, const SynthOptions& options,
                                    const body::ProceduralBodyParams& bp, const SynthesizeOptions& ds) {
  const auto t0 = std::chrono::steady_clock::now();
  // Sizes first, before the body, the motion or any frame is built.
  validate_synth_options(options);
  const int test_frames = ds.test_frames < 0 ? options.frames : ds.test_frames;
  require(test_frames >= 1 && test_frames <= kMaxSynthFrames, ErrorCode::kInvalidArgument,
          "synthesize_dataset: test_frames = " + std::to_string(test_frames) + " is outside [1, " +
              std::to_string(kMaxSynthFrames) + "]");
  // An unusable output folder (a regular file, or under one) is refused before the expensive part.
  if (!make_dirs(root)) fail(ErrorCode::kIo, root + ": cannot create the dataset folder");
  const body::BodyModel model = body::make_procedural_body(bp);
  const int total = options.frames + test_frames;
  SequenceSynth synth(model, options);
  SubjectInfo info;
  info.subject = std::string("procedural_") + outfit_name(options.outfit);
  info.body_model = model.name;
  info.joints = model.num_joints;
  info.shape_coefficients = model.num_shape;
  info.body_params = {
      {"height", bp.height}, {"girth", bp.girth}, {"hips", bp.hips}, {"target_vertices", bp.target_vertices}};
  info.outfit = outfit_name(options.outfit);
  info.fps = options.fps;
  info.seed = options.seed;
  info.normalized = options.normalize;
  info.raw_scan = options.scan.raw;
  SynthesizeReport r;
  r.body_vertices = model.num_vertices;
  for (const Garment& g : synth.outfit().garments)
    r.garments.push_back(g.name), r.garment_vertices.push_back(g.num_vertices());
  r.scan_points_min = 1 << 30;
  DatasetWriter writer(root, info);
  for (Split split : {Split::kTrain, Split::kTest}) {
    // Each split is its own sequence (its own motion and frame count); the outfit is the same.
    SynthOptions so = options;
    so.frames = split == Split::kTrain ? options.frames : test_frames;
    SequenceSynth split_synth(model, so);
    split_synth.run(split, [&](const FrameState& st) {
      const auto w0 = std::chrono::steady_clock::now();
      CaptureFrame f;
      f.points = st.scan.points;
      f.normals = st.scan.normals;
      f.poses = st.pose;
      f.trans = st.trans;
      f.betas = st.betas;
      if (ds.store_body_vertices) f.body_vertices = st.body_vertices;
      writer.add(split_name(split), f);
      r.seconds_write += std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      r.seconds_sim += st.seconds_sim;
      r.seconds_scan += st.seconds_scan;
      const int n = static_cast<int>(st.scan.points.size() / 3);
      r.scan_points_min = std::min(r.scan_points_min, n);
      r.scan_points_max = std::max(r.scan_points_max, n);
      (split == Split::kTrain ? r.frames_train : r.frames_test)++;
      const std::string msg = std::string(split_name(split)) + " frame " + std::to_string(st.index + 1);
      if (ds.progress && !ds.progress(r.frames_train + r.frames_test, total, msg))
        fail(ErrorCode::kCancelled, "dataset synthesis cancelled");
    });
    (split == Split::kTrain ? r.motion_train : r.motion_test) = split_synth.motion().source;
    writer.set_motion(split_name(split), split_synth.motion().source);
  }
  writer.finish();
  r.seconds_total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace skirt::synth
