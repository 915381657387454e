/* raw_enums.h: C API calls with an arbitrary integer where an enum goes, as a C caller can make them.
 * C++ may not even load an out-of-range value of an enum type (UBSan's -fsanitize=enum), so the C++
 * misuse tests pass such integers through these C functions (raw_enums.c), where the conversion is defined. */
#ifndef SKIRT_TESTS_RAW_ENUMS_H
#define SKIRT_TESTS_RAW_ENUMS_H
#include <stddef.h>
#include <stdint.h>

#include "skirt.h"

#ifdef __cplusplus
extern "C" {
#endif
const char* raw_status_string(int32_t status);
skirt_status raw_dataset_frame_count(const skirt_dataset* dataset, int32_t split, int32_t* frames);
skirt_status raw_dataset_scan(const skirt_dataset* dataset, int32_t split, int32_t frame, float* points, float* normals,
                              size_t capacity, size_t* count);
skirt_status raw_body_evaluate(skirt_context* ctx, const skirt_body* body, const skirt_dataset* dataset, int32_t split,
                               skirt_metrics* out);
#ifdef __cplusplus
}
#endif
#endif
