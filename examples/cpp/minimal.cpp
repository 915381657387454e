// minimal.cpp: the smallest C++ host of skirt (header-only wrapper skirt.hpp over the C API): the
// built-in body, a tiny synthetic dataset, a tiny training run, one animated pose; prints the point
// count and the bounding box. Usage: minimal_cpp [work_folder] (default: ./skirt-minimal-cpp).
#include <algorithm>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "skirt.hpp"

int main(int argc, char** argv) {
  const std::string folder = argc > 1 ? argv[1] : "skirt-minimal-cpp";
  try {
    skirt::Context ctx;
    const skirt::Body body = skirt::Body::procedural();

    skirt::SynthOptions so;
    so.outfit = "short_skirt";
    so.train_frames = 2;
    so.test_frames = 1;
    so.scan_points = 2000;
    so.use_bvh = 0;  // procedural motion: no external clips
    const skirt::Dataset data = skirt::Dataset::synthesize(ctx, folder, so);

    // Small enough for a CPU in seconds; the keys are those of skirt::config_json.
    skirt::TrainOptions to;
    to.overrides_json = R"({"batch": 2, "scan_points": 800,
      "coarse": {"query_res": 32, "epochs": 1, "code_dim": 16, "width": 32},
      "fine": {"query_res": 32, "epochs": 1, "width": 32, "unet_nf": 4, "pose_feat": 8, "geom_feat": 8,
               "geom_map_res": 16, "lbs_width": 32, "lbs_warmup_steps": 10},
      "field": {"res_xy": 16, "res_z": 8}})";
    skirt::Avatar avatar = skirt::Avatar::train(ctx, data, to);

    std::vector<float> pose, trans, points, normals;
    data.pose(SKIRT_SPLIT_TEST, 0, body.num_joints(), pose, trans);
    avatar.animate(ctx, pose, {}, 1, points, normals, &body);

    float lo[3], hi[3];
    std::fill(lo, lo + 3, std::numeric_limits<float>::max());
    std::fill(hi, hi + 3, -std::numeric_limits<float>::max());
    for (size_t i = 0; i < points.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], points[i]);
      hi[i % 3] = std::max(hi[i % 3], points[i]);
    }
    std::printf("points %d\n", avatar.num_points());
    std::printf("bbox min %.4f %.4f %.4f max %.4f %.4f %.4f\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    return 0;
  } catch (const skirt::ApiError& e) {
    std::fprintf(stderr, "skirt error (%s): %s\n", skirt_status_string(e.status()), e.what());
    return 1;
  }
}
