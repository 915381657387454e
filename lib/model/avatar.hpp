// avatar.hpp: a trained avatar and what animates it.
// Avatar: one versioned binary file (base/container.hpp, magic "SKIRTAVT") holding the config, how to rebuild
// the body (a procedural spec, or a user model file named by path and SHA-256: licence-gated models
// are never copied in), the fine network's weights, codes and BN running statistics, the canonical
// coarse points and the coarse network (to evaluate the coarse shape at other surface points), the
// field's weights at the queries (the L_LBS targets) and the query set.
// Animator: everything pose-independent (coarse points, skinning weights, geometry features) is
// computed once per avatar; each batch of poses then runs posing, posmap, UNet, decoder, composition.
// It can also animate other surface points than the avatar's queries, which adaptive upsampling uses.
#pragma once

#include <CL/cl.h>

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "body/body_model.hpp"
#include "body/posmap.hpp"
#include "geometry/metrics.hpp"
#include "model/capture.hpp"
#include "model/config.hpp"
#include "model/upsample.hpp"

namespace skirt {
class Runtime;
}

namespace skirt::model {

constexpr uint32_t kAvatarVersion = 1;

// One outfit of a multi-outfit avatar (outfits.hpp): its codes and what depends on them.
struct Outfit {
  std::string name;
  std::vector<float> z_fine, z_coarse;  // z_coarse empty without a coarse stage
  std::vector<float> coarse_points;     // [3][Q] (empty when base_points = body)
  std::vector<float> w_field;           // [J][Q] (empty when unused)
};

// Where the codes lie in the fine and coarse network stores (floats).
struct CodeLayout {
  size_t fine_off = 0, fine_n = 0, coarse_off = 0, coarse_n = 0;
};

struct Avatar {
  ModelConfig config;
  nlohmann::json body_spec;                        // {"kind": "procedural", ...} or {"kind": "npz", "path", "sha256"}
  std::vector<float> params, state;                // fine network store: parameters and BN running statistics
  std::vector<float> coarse_points;                // [3][Q] canonical coarse points (empty when base_points = body)
  std::vector<float> coarse_params, coarse_state;  // the coarse network (for points off the query set)
  std::vector<float> w_field;                      // [J][Q] field weights at the queries (empty when unused)
  std::vector<int> query_face;                     // [Q]
  std::vector<float> query_bary;                   // [Q*3]
  nlohmann::json meta;                             // training summary (epochs, final losses, timings)
  // Every outfit (outfits.hpp); empty in files from before multi-outfit training (one outfit, in the
  // stores). The selected outfit's codes, coarse points and field weights are those above.
  std::vector<Outfit> outfits;
  int outfit = 0;  // the selected one
  CodeLayout code_layout;

  void save(const std::string& path) const;
  // Throws kIo, kFormat (damaged) or kVersion (newer file).
  static Avatar load(const std::string& path);
  // The same from the file's bytes in memory; `where` names it in errors.
  static Avatar parse(std::vector<unsigned char> bytes, const std::string& where);
  int num_points() const { return static_cast<int>(query_face.size()); }
};

// Rebuilds the body an avatar or dataset names (procedural, or a user .npz whose SHA-256 must match).
// The spec is checked first (check_body_spec); the .npz path must name a regular file of bounded size.
body::BodyModel body_from_spec(const nlohmann::json& spec);
// Throws kFormat naming `where` unless spec is an object of a known kind whose fields have the right
// types and finite, representable values ({"kind": "procedural", "height": 1.7, ...} or {"kind": "npz",
// "path": "...", "sha256": "..."}, optional "betas": [numbers]).
void check_body_spec(const nlohmann::json& spec, const std::string& where);

// Evaluation of an avatar on captured frames: the paper's metrics and point uniformity (the spread of
// the kNN radii of the predicted points: mean distance to the 4 nearest neighbours).
struct EvalResult {
  geometry::Metrics metrics;
  double radius_mean = 0, radius_std = 0;
};

class Stage;
class FineNet;
class CoarseNet;
class Subject;
struct PosedFrames;

class Animator {
 public:
  // body must be the avatar's body (its query set is checked). batch: frames per network pass.
  // queries: other surface points to animate instead of the avatar's own query set (null: its own);
  // the coarse points there come from the avatar's coarse network, field weights from the field.
  Animator(Runtime& rt, const Avatar& avatar, const body::BodyModel& body, int batch = 4,
           const body::QuerySet* queries = nullptr);
  ~Animator();
  // Re-targets the animator to other surface points, keeping the networks (and field) loaded.
  void set_queries(const body::QuerySet& queries);
  int num_points() const;
  int batch() const { return batch_; }
  // The pose-independent per-point data, read back: skinning weights [J][Q] (predicted, the field's
  // or the body's, per the config) and the canonical base points [3][Q] they apply to.
  std::vector<float> skinning_weights();
  std::vector<float> base_points() const;
  // poses F*J*3 (axis-angle), trans F*3 or empty. Outputs [F][Q][3] points and unit normals.
  void animate(const std::vector<float>& poses, const std::vector<float>& trans, int frames, std::vector<float>& points,
               std::vector<float>& normals);
  // The same written on the device into caller buffers of the runtime's context (frames*Q*3 floats
  // each, interleaved [F][Q][3]); no host copy of the points. The queue is finished on return.
  void animate_device(const std::vector<float>& poses, const std::vector<float>& trans, int frames, cl_mem points,
                      cl_mem normals);
  // animate() followed by adaptive upsampling (upsample.hpp) per frame: each frame's [n_f][3] points
  // and normals, the query-set points first, then the new samples (n_f <= upsampled_max_points).
  void animate_upsampled(const std::vector<float>& poses, const std::vector<float>& trans, int frames,
                         const UpsampleOptions& options, std::vector<std::vector<float>>& points,
                         std::vector<std::vector<float>>& normals);
  // Metrics (CD, NML) of the avatar on captured frames (scans and poses), one batch at a time; the
  // predictions are also returned per frame when `points` is not null. With `upsample`, the metrics
  // and the uniformity are those of the upsampled clouds. progress(done, total) is called once the
  // frames are loaded (done = 0) and after each batch, in frames; returning false cancels
  // (Error(kCancelled)).
  EvalResult evaluate(const std::vector<CaptureFrame>& frames, int scan_points,
                      std::vector<std::vector<float>>* points = nullptr,
                      std::vector<std::vector<float>>* normals = nullptr, const UpsampleOptions* upsample = nullptr,
                      const std::function<bool(int done, int total)>& progress = {});

 private:
  void bind_queries(bool own);
  void run_batch(const PosedFrames& posed, int first, int count);
  // Appends one frame's upsampled points to P, N (interleaved; the frame's base prediction on entry).
  void upsample_frame(const float* pose, const float* trans, const UpsampleOptions& o, uint32_t seed,
                      std::vector<float>& P, std::vector<float>& N);
  Runtime& rt_;
  const Avatar& avatar_;
  int batch_;
  std::unique_ptr<Subject> subject_;
  std::unique_ptr<FineNet> net_;
  std::unique_ptr<Stage> stage_;
  std::unique_ptr<struct AnimatorBuffers> bufs_;
  std::unique_ptr<CoarseNet> coarse_;            // for base points off the avatar's own queries
  std::unique_ptr<struct AnimatorField> field_;  // the same for the field's weights (ablation b)
  std::unique_ptr<Animator> extra_;              // batch-1 animator at upsampling's samples
};

}  // namespace skirt::model
