// subject.hpp: everything pose-independent that training and animation need for one body: the query
// sets at the coarse and fine resolutions (face, barycentric, UV), the template and canonical body
// at the queries, the body's own skinning weights there, and the posmap raster. Plus FrameStore,
// every frame of a capture prepared on the device once (joint transforms, posed body at the queries,
// UNet posmaps, subsampled scans), so a training step only copies device blocks.
#pragma once

#include <algorithm>
#include <memory>
#include <vector>

#include "body/body_model.hpp"
#include "body/posmap.hpp"
#include "field/lbs_field.hpp"
#include "model/capture.hpp"
#include "model/config.hpp"
#include "runtime/buffer.hpp"

namespace skirt::model {

// Per-query constants, channel-first [C][Q] on device (host copies kept for saving and tests).
struct QueryData {
  body::QuerySet set;
  int Q = 0;
  // bhat: the shaped body without pose blend shapes (L_reproj's b-hat only for bodies without them).
  std::vector<float> tpos, tnrm, bhat, w_body, uv;  // [3][Q], [3][Q], [3][Q], [J][Q], [2][Q]
  Buffer d_tpos, d_tnrm, d_bhat, d_w_body, d_uv;
  std::vector<unsigned char> on_leg;  // [Q]: the body weights' dominant joint is a leg joint (regions.hpp)
  Buffer d_on_leg;                    // [Q] on_leg as floats 0 / 1 (loss.reproj_offset_legs' mask)
  std::vector<unsigned char> region;  // [Q]: the Region (regions.hpp) of the body weights' dominant joint
  // The shaped body's vertices whose dominant joint is the left ([0]) or right ([1]) leg's, xyz
  // interleaved: a property of the body, not of the query set (field.body_near_legs 2 reads them).
  std::vector<float> leg_vertices[2];
};

class Subject {
 public:
  Subject(Runtime& rt, const body::BodyModel& body, const std::vector<float>& betas, const ModelConfig& cfg);
  const body::BodyModel& body() const { return body_; }
  const std::vector<float>& betas() const { return betas_; }
  int joints() const { return body_.num_joints; }
  const QueryData& coarse() const { return coarse_; }
  const QueryData& fine() const { return fine_; }
  const body::UvRaster& posmap_raster() const { return posmap_raster_; }
  int posmap_res() const { return posmap_raster_.resolution; }
  // Replaces the fine query set by arbitrary surface points (adaptive upsampling's samples).
  void set_fine_queries(Runtime& rt, const body::QuerySet& set) { build_query_data(rt, set, fine_); }

 private:
  void build_queries(Runtime& rt, int res, QueryData& q);
  void build_query_data(Runtime& rt, const body::QuerySet& set, QueryData& q);
  body::BodyModel body_;
  std::vector<float> betas_;
  QueryData coarse_, fine_;
  body::UvRaster posmap_raster_;
};

// The pre-diffused LBS field of a body at the config's grid (the L_LBS target, ablation (b)'s weights).
field::LbsField build_field(Runtime& rt, const body::BodyModel& body, const ModelConfig& cfg);

// The field's weights at base points ([3][Q] on device) into w ([J][Q], allocated here): with coarse base
// points and field.body_near > 0, blended towards the body's weights at the queries where the base lies
// near its body point (body_near_share's blend). Every user of the field at base points goes through here.
// With `freedom`, also lbs_freedom's m at the same points, from the same share (fine.lbs_pin).
void query_field(Runtime& rt, const field::LbsField& fld, const ModelConfig& cfg, const QueryData& q,
                 const Buffer& base, Buffer& w, Buffer* freedom = nullptr);
// The LBS network's freedom at base points ([3][Q] on device) into m ([Q], allocated here): 1 - the share
// of the body's weights query_field gives each point (body_near_share), so with fine.lbs_pin the weights
// are the body's where the field's are, the network's beyond. 1 everywhere without field.body_near. For
// callers that hold the field's weights already (an avatar's own queries); else query_field's freedom.
void lbs_freedom(Runtime& rt, const ModelConfig& cfg, const QueryData& q, const Buffer& base, Buffer& m);
// The ramp of every blend by the distance of a base point from its body point: 1 within `near`, 0
// beyond 2 near, linear between (body_near_blend's weights, CoarseNet::canonical_shape's normals and,
// with fine.base_near, its points).
inline double near_gate(double distance, double near) { return std::clamp(2.0 - distance / near, 0.0, 1.0); }
// The share of the body's weights at each query on host arrays: g = near_gate(|base - bhat|, d) times
// keep[i] (null: 1) ([3][Q] points).
std::vector<float> body_near_share(float d, int Q, const float* base, const float* bhat, const float* keep = nullptr);
// The blend on host arrays: w = g w_body + (1 - g) w with g body_near_share's ([J][Q] weights).
void body_near_blend(float d, int J, int Q, const float* base, const float* bhat, const float* w_body, float* w,
                     const float* keep = nullptr);
// How clearly each on-leg query's base point ([3][Q]) belongs to one leg: with d_near <= d_far its
// distances to the nearest vertex of either leg (QueryData::leg_vertices), r = d_near / d_far; keep = 1
// for r <= kLegClear, 0 for r >= kLegAmbiguous (between the legs, as a skirt's hem), linear between;
// 1 at the queries off the legs.
constexpr float kLegClear = 0.5f, kLegAmbiguous = 0.75f;
std::vector<float> leg_clarity(int Q, const float* base, const unsigned char* on_leg,
                               const std::vector<float> (&leg_vertices)[2]);

// True when the body carries pose blend shapes, so L_reproj's b-hat differs from frame to frame.
bool has_pose_blend_shapes(const body::BodyModel& body);

// Floats per joint transform: the rows of its 3x4 affine matrix (canonical -> posed).
constexpr int kAffineFloats = 12;

// Posed-body data of frames on device, laid out per frame.
struct PosedFrames {
  int frames = 0;
  Buffer A;         // [F][J][12] row-major 3x4 canonical -> posed
  Buffer b_coarse;  // [F][3][Qc] posed body at the coarse queries
  Buffer b_fine;    // [F][3][Qf]
  Buffer posmaps;   // [F][3][R][R] UNet input (posed body in UV space, background 0)
  // L_reproj's canonical body b-hat per frame: zero pose with shape and pose blend shapes, [F][3][Q].
  // Empty unless requested and the body has pose blend shapes (else QueryData::bhat is every frame's).
  Buffer bhat_coarse, bhat_fine;
};

// Poses `poses` (F*J*3) with translations (F*3 or empty) and fills PosedFrames on device; with_bhat
// adds the per-frame b-hat (bodies with pose blend shapes only).
PosedFrames pose_frames(Runtime& rt, const Subject& s, const std::vector<float>& poses, const std::vector<float>& trans,
                        int frames, bool with_coarse, bool with_bhat);

// All frames of a capture split on device: posed data plus scans subsampled to a fixed count.
struct FrameStore {
  PosedFrames posed;
  int spad = 0;                // scan points per frame slot (multiple of geometry::kPointPad)
  std::vector<int> counts;     // scan points per frame
  Buffer scans, scan_normals;  // [F][3][spad]
  std::vector<std::string> names;
  int frames() const { return posed.frames; }
};

// with_bhat: the per-frame b-hat for L_reproj (see PosedFrames).
FrameStore make_frame_store(Runtime& rt, const Subject& s, const std::vector<CaptureFrame>& frames, int scan_points,
                            uint32_t seed, bool with_coarse, bool with_bhat);

// Copies `bytes` from src+src_off to dst+dst_off on the device queue (no host round trip).
void copy_device(Runtime& rt, cl_mem src, size_t src_off, cl_mem dst, size_t dst_off, size_t bytes);

}  // namespace skirt::model
