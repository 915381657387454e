/* ctest_capi_handles.c: a C99 program (public header only, linked with libskirt) that calls every
 * handle-taking function of the C API with NULL handles and NULL outputs: each must return
 * SKIRT_ERROR_INVALID_ARGUMENT with a message, clear its output handle, and never crash. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "skirt.h"

static int failures = 0;
#define EXPECT_STATUS(call, want)                                                                        \
  do {                                                                                                   \
    skirt_status got_ = (call);                                                                          \
    if (got_ != (want)) {                                                                                \
      fprintf(stderr, "%s:%d: %s returned %d (%s), expected %d\n", __FILE__, __LINE__, #call, (int)got_, \
              skirt_last_error(), (int)(want));                                                          \
      ++failures;                                                                                        \
    } else if (got_ != SKIRT_OK && skirt_last_error()[0] == '\0') {                                      \
      fprintf(stderr, "%s:%d: %s failed without a message\n", __FILE__, __LINE__, #call);                \
      ++failures;                                                                                        \
    }                                                                                                    \
  } while (0)
#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

int main(void) {
  const skirt_status A = SKIRT_ERROR_INVALID_ARGUMENT;
  skirt_context* ctx = NULL;
  skirt_body* body = NULL;
  skirt_body* other = (skirt_body*)&failures;
  skirt_dataset* ds = (skirt_dataset*)&failures; /* a non-NULL value that must be cleared */
  skirt_avatar* av = (skirt_avatar*)&failures;
  skirt_metrics m;
  skirt_device_info info;
  skirt_gemm_report rep;
  skirt_tune_options tune;
  float pose[72], pts[300], nrm[300], trans[3] = {0, 0, 0};
  size_t n = 0;
  int32_t i32 = 0;
  void *a = NULL, *b = NULL;
  char buf[16];

  memset(pose, 0, sizeof pose);
  skirt_metrics_init(&m);
  skirt_device_info_init(&info);
  skirt_gemm_report_init(&rep);
  skirt_tune_options_init(&tune);

  /* Context-taking functions with a NULL context. */
  EXPECT_STATUS(skirt_context_device_info(NULL, &info), A);
  EXPECT_STATUS(skirt_context_cl_handles(NULL, &a, &b), A);
  EXPECT_STATUS(skirt_context_info_json(NULL, buf, sizeof buf, &n), A);
  EXPECT_STATUS(skirt_context_warmup(NULL), A);
  EXPECT_STATUS(skirt_context_gemm_selftest(NULL, 16, 16, 16, 1, &rep), A);
  EXPECT_STATUS(skirt_context_tune(NULL, &tune), A);
  EXPECT_STATUS(skirt_dataset_synthesize(NULL, "x", NULL, &ds), A);
  CHECK(ds == NULL);
  EXPECT_STATUS(skirt_metrics_compute(NULL, pts, nrm, 100, pts, nrm, 100, &m), A);
  CHECK(strcmp(skirt_context_last_error(NULL), "context handle is NULL") == 0);
  EXPECT_STATUS(skirt_context_create_from_cl(NULL, NULL, NULL, &ctx), A);
  CHECK(ctx == NULL);

  if (skirt_context_create(NULL, &ctx) != SKIRT_OK || skirt_body_create_procedural(NULL, &body) != SKIRT_OK) {
    fprintf(stderr, "setup failed: %s\n", skirt_last_error());
    return 1;
  }
  /* Body, dataset and avatar functions with NULL handles. */
  EXPECT_STATUS(skirt_body_info(NULL, &i32, &i32, &i32), A);
  EXPECT_STATUS(skirt_body_pose(ctx, NULL, pose, trans, 1, pts, 300), A);
  EXPECT_STATUS(skirt_body_posmap(ctx, NULL, pose, trans, 8, pts, 300), A);
  EXPECT_STATUS(skirt_body_load_npz(NULL, &other), A);
  CHECK(other == NULL);
  other = (skirt_body*)&failures;
  EXPECT_STATUS(skirt_motion_load(NULL, "x.bvh", 1, 0, NULL, NULL, 0, &i32), A);
  EXPECT_STATUS(skirt_dataset_open(NULL, &ds), A);
  EXPECT_STATUS(skirt_dataset_frame_count(NULL, SKIRT_SPLIT_TRAIN, &i32), A);
  EXPECT_STATUS(skirt_dataset_scan(NULL, SKIRT_SPLIT_TRAIN, 0, NULL, NULL, 0, &n), A);
  EXPECT_STATUS(skirt_dataset_pose(NULL, SKIRT_SPLIT_TRAIN, 0, pose, 72, trans), A);
  EXPECT_STATUS(skirt_train(ctx, NULL, NULL, &av), A);
  CHECK(av == NULL);
  EXPECT_STATUS(skirt_avatar_save(NULL, "x.skirt"), A);
  EXPECT_STATUS(skirt_avatar_load(NULL, &av), A);
  EXPECT_STATUS(skirt_avatar_body(NULL, &other), A);
  CHECK(other == NULL);
  EXPECT_STATUS(skirt_avatar_num_points(NULL, &i32), A);
  EXPECT_STATUS(skirt_avatar_animate(ctx, NULL, body, pose, trans, 1, pts, nrm, 300), A);
  EXPECT_STATUS(skirt_avatar_animate_cl(ctx, NULL, body, pose, trans, 1, &a, &b), A);
  EXPECT_STATUS(skirt_avatar_evaluate(ctx, NULL, body, NULL, SKIRT_SPLIT_TEST, &m), A);
  EXPECT_STATUS(skirt_render_points(NULL, NULL, 10, NULL, (uint8_t*)buf, sizeof buf), A);
  EXPECT_STATUS(skirt_render_png(NULL, NULL, 10, NULL, "x.png"), A);
  EXPECT_STATUS(skirt_ply_read(NULL, NULL, NULL, 0, &n, &i32), A);
  EXPECT_STATUS(skirt_ply_write(NULL, pts, NULL, 10), A);
  EXPECT_STATUS(skirt_config_json(NULL, NULL, 4, &n), A); /* capacity without a buffer */

  /* NULL outputs. */
  EXPECT_STATUS(skirt_device_count(NULL), A);
  EXPECT_STATUS(skirt_context_create(NULL, NULL), A);
  EXPECT_STATUS(skirt_body_create_procedural(NULL, NULL), A);
  EXPECT_STATUS(skirt_dataset_frame_count(NULL, SKIRT_SPLIT_TRAIN, NULL), A);
  EXPECT_STATUS(skirt_metrics_compute(ctx, pts, nrm, 100, pts, nrm, 100, NULL), A);

  /* A NaN pose through the C header: SKIRT_ERROR_INVALID_VALUE. */
  pose[4] = (float)NAN;
  {
    int32_t v = 0;
    static float verts[7200 * 3 * 2];
    CHECK(skirt_body_info(body, &v, NULL, NULL) == SKIRT_OK);
    CHECK((size_t)v * 3 <= sizeof verts / sizeof verts[0]);
    EXPECT_STATUS(skirt_body_pose(ctx, body, pose, NULL, 1, verts, (size_t)v * 3), SKIRT_ERROR_INVALID_VALUE);
    CHECK(strstr(skirt_context_last_error(ctx), "NaN") != NULL);
  }

  /* Destroy functions accept NULL. */
  skirt_avatar_destroy(NULL);
  skirt_dataset_destroy(NULL);
  skirt_body_destroy(NULL);
  skirt_context_destroy(NULL);
  skirt_body_destroy(body);
  skirt_context_destroy(ctx);

  if (failures)
    fprintf(stderr, "%d check(s) failed\n", failures);
  else
    printf("ctest_capi_handles: all checks passed\n");
  return failures ? 1 : 0;
}
