/* raw_enums.c: forwards integers to the C API's enum parameters; see raw_enums.h for why this is C. */
#include "raw_enums.h"

const char* raw_status_string(int32_t status) { return skirt_status_string((skirt_status)status); }

skirt_status raw_dataset_frame_count(const skirt_dataset* dataset, int32_t split, int32_t* frames) {
  return skirt_dataset_frame_count(dataset, (skirt_split)split, frames);
}

skirt_status raw_dataset_scan(const skirt_dataset* dataset, int32_t split, int32_t frame, float* points, float* normals,
                              size_t capacity, size_t* count) {
  return skirt_dataset_scan(dataset, (skirt_split)split, frame, points, normals, capacity, count);
}

skirt_status raw_body_evaluate(skirt_context* ctx, const skirt_body* body, const skirt_dataset* dataset, int32_t split,
                               skirt_metrics* out) {
  return skirt_body_evaluate(ctx, body, dataset, (skirt_split)split, out);
}
