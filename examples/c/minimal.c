/* minimal.c: the smallest C host of skirt: a context, the built-in procedural body, a tiny synthetic
 * dataset (short skirt), a tiny training run, one animated pose; prints the point count and the
 * bounding box. Usage: minimal [work_folder] (default: ./skirt-minimal-c). */
#include <float.h>
#include <stdio.h>
#include <stdlib.h>

#include "skirt.h"

/* Small enough for a CPU in seconds; the keys are those of skirt_config_json. */
static const char* kTinyConfig =
    "{\"batch\": 2, \"scan_points\": 800, \"coarse\": {\"query_res\": 32, \"epochs\": 1, \"code_dim\": 16, "
    "\"width\": 32}, \"fine\": {\"query_res\": 32, \"epochs\": 1, \"width\": 32, \"unet_nf\": 4, \"pose_feat\": 8, "
    "\"geom_feat\": 8, \"geom_map_res\": 16, \"lbs_width\": 32, \"lbs_warmup_steps\": 10}, \"field\": {\"res_xy\": 16, "
    "\"res_z\": 8}}";

static int fail(skirt_context* ctx, const char* what, skirt_status s) {
  fprintf(stderr, "%s failed: %s: %s\n", what, skirt_status_string(s),
          ctx ? skirt_context_last_error(ctx) : skirt_last_error());
  return 1;
}

int main(int argc, char** argv) {
  const char* folder = argc > 1 ? argv[1] : "skirt-minimal-c";
  skirt_context* ctx = NULL;
  skirt_body* body = NULL;
  skirt_dataset* data = NULL;
  skirt_avatar* avatar = NULL;
  skirt_synth_options so;
  skirt_train_options to;
  float *pose = NULL, *points = NULL, *normals = NULL;
  float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
  int32_t joints = 0, n = 0, i, k;
  skirt_status s;
  int rc = 1;

  if ((s = skirt_context_create(NULL, &ctx)) != SKIRT_OK) return fail(NULL, "skirt_context_create", s);
  if ((s = skirt_body_create_procedural(NULL, &body)) != SKIRT_OK) {
    fail(NULL, "skirt_body_create_procedural", s);
    goto done;
  }
  if ((s = skirt_body_info(body, NULL, &joints, NULL)) != SKIRT_OK) {
    fail(NULL, "skirt_body_info", s);
    goto done;
  }

  skirt_synth_options_init(&so);
  so.outfit = "short_skirt";
  so.train_frames = 2;
  so.test_frames = 1;
  so.scan_points = 2000;
  so.use_bvh = 0; /* procedural motion: no external clips */
  if ((s = skirt_dataset_synthesize(ctx, folder, &so, &data)) != SKIRT_OK) {
    fail(ctx, "skirt_dataset_synthesize", s);
    goto done;
  }

  skirt_train_options_init(&to);
  to.overrides_json = kTinyConfig;
  if ((s = skirt_train(ctx, data, &to, &avatar)) != SKIRT_OK) {
    fail(ctx, "skirt_train", s);
    goto done;
  }

  /* Animate one pose: the first test frame's pose, here with zero translation. */
  if ((s = skirt_avatar_num_points(avatar, &n)) != SKIRT_OK) {
    fail(NULL, "skirt_avatar_num_points", s);
    goto done;
  }
  pose = (float*)calloc((size_t)joints * 3, sizeof(float));
  points = (float*)malloc((size_t)n * 3 * sizeof(float));
  normals = (float*)malloc((size_t)n * 3 * sizeof(float));
  if (!pose || !points || !normals) goto done;
  {
    float trans[3];
    if ((s = skirt_dataset_pose(data, SKIRT_SPLIT_TEST, 0, pose, (size_t)joints * 3, trans)) != SKIRT_OK) {
      fail(NULL, "skirt_dataset_pose", s);
      goto done;
    }
  }
  if ((s = skirt_avatar_animate(ctx, avatar, body, pose, NULL, 1, points, normals, (size_t)n * 3)) != SKIRT_OK) {
    fail(ctx, "skirt_avatar_animate", s);
    goto done;
  }
  for (i = 0; i < n; ++i)
    for (k = 0; k < 3; ++k) {
      const float v = points[3 * i + k];
      if (v < lo[k]) lo[k] = v;
      if (v > hi[k]) hi[k] = v;
    }
  printf("points %d\n", (int)n);
  printf("bbox min %.4f %.4f %.4f max %.4f %.4f %.4f\n", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
  rc = 0;

done:
  free(pose);
  free(points);
  free(normals);
  skirt_avatar_destroy(avatar);
  skirt_dataset_destroy(data);
  skirt_body_destroy(body);
  skirt_context_destroy(ctx);
  return rc;
}
