/* ctest_capi.c: a C99 program compiled against the public header only and linked with libskirt:
 * versions, status strings, device enumeration, context lifetime, NULL handles and bad options. */
#include <stdio.h>
#include <string.h>

#include "skirt.h"

static int failures = 0;
#define CHECK(cond)                                                            \
  do {                                                                         \
    if (!(cond)) {                                                             \
      fprintf(stderr, "%s:%d: CHECK failed: %s\n", __FILE__, __LINE__, #cond); \
      ++failures;                                                              \
    }                                                                          \
  } while (0)

int main(void) {
  size_t n = 0, i;
  skirt_context* ctx = NULL;
  skirt_context_options o;
  skirt_device_info info;
  skirt_gemm_report rep;
  char small[4];
  size_t need = 0;

  CHECK(skirt_version_major() == SKIRT_VERSION_MAJOR);
  CHECK(skirt_version_minor() == SKIRT_VERSION_MINOR);
  CHECK(strcmp(skirt_version_string(), SKIRT_VERSION_STRING) == 0);
  CHECK(strcmp(skirt_status_string(SKIRT_OK), "success") == 0);
  for (i = 0; i <= 13; ++i) CHECK(skirt_status_string((skirt_status)i)[0] != '\0');
  /* Any integer a C caller passes (C++ may not even form such a value, so this lives in C). */
  CHECK(strcmp(skirt_status_string((skirt_status)12345), "unknown status") == 0);

  CHECK(skirt_device_count(NULL) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(skirt_last_error(), "count") != NULL);
  CHECK(skirt_device_count(&n) == SKIRT_OK);
  CHECK(n >= 1);
  skirt_device_info_init(&info);
  CHECK(skirt_device_get(n, &info) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(skirt_device_get(0, NULL) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(skirt_device_get(0, &info) == SKIRT_OK);
  CHECK(info.device_name[0] != '\0');

  /* Options without struct_size are refused, not misread. */
  memset(&o, 0, sizeof o);
  CHECK(skirt_context_create(&o, &ctx) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(ctx == NULL);
  skirt_context_options_init(&o);
  o.device_name = "no-such-device-anywhere";
  o.use_environment = 0;
  CHECK(skirt_context_create(&o, &ctx) == SKIRT_ERROR_NO_DEVICE);
  CHECK(strstr(skirt_last_error(), "available devices") != NULL);
  CHECK(skirt_context_create(NULL, NULL) == SKIRT_ERROR_INVALID_ARGUMENT);

  CHECK(skirt_context_create(NULL, &ctx) == SKIRT_OK);
  CHECK(ctx != NULL);
  skirt_device_info_init(&info);
  CHECK(skirt_context_device_info(ctx, &info) == SKIRT_OK);
  CHECK(skirt_context_device_info(NULL, &info) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(skirt_context_device_info(ctx, NULL) == SKIRT_ERROR_INVALID_ARGUMENT);
  CHECK(strstr(skirt_context_last_error(ctx), "info") != NULL);

  CHECK(skirt_context_info_json(ctx, NULL, 0, &need) == SKIRT_OK);
  CHECK(need > 10);
  CHECK(skirt_context_info_json(ctx, small, sizeof small, &need) == SKIRT_ERROR_INVALID_SIZE);
  CHECK(strlen(small) == 3);

  skirt_gemm_report_init(&rep);
  CHECK(skirt_context_gemm_selftest(ctx, 1024, 64, 64, 2, &rep) == SKIRT_OK);
  CHECK(rep.gflops > 0.0 && rep.max_rel_error < 1e-5);
  CHECK(skirt_context_gemm_selftest(ctx, 0, 5, 0, 2, &rep) == SKIRT_ERROR_INVALID_SIZE);
  CHECK(skirt_context_gemm_selftest(ctx, 16, 16, 16, 2, NULL) == SKIRT_ERROR_INVALID_ARGUMENT);

  skirt_context_destroy(ctx);
  skirt_context_destroy(NULL); /* harmless */
  CHECK(strcmp(skirt_context_last_error(NULL), "context handle is NULL") == 0);

  if (failures)
    fprintf(stderr, "%d check(s) failed\n", failures);
  else
    printf("ctest_capi: all checks passed\n");
  return failures ? 1 : 0;
}
