/* consumer.c: a C host of an installed skirt (found by find_package or pkg-config): the header and
 * library versions agree and the built-in body is usable. Prints "consumer ok" on success. */
#include <stdio.h>
#include <string.h>

#include "skirt.h"

int main(void) {
  skirt_body* body = NULL;
  int32_t v = 0, j = 0, f = 0;
  if (strcmp(skirt_version_string(), SKIRT_VERSION_STRING) != 0) {
    fprintf(stderr, "header %s, library %s\n", SKIRT_VERSION_STRING, skirt_version_string());
    return 1;
  }
  if (skirt_body_create_procedural(NULL, &body) != SKIRT_OK || skirt_body_info(body, &v, &j, &f) != SKIRT_OK) {
    fprintf(stderr, "%s\n", skirt_last_error());
    return 1;
  }
  skirt_body_destroy(body);
  if (j != 24 || v <= 0 || f <= 0) return 1;
  printf("consumer ok: skirt %s, body %d vertices %d joints\n", skirt_version_string(), (int)v, (int)j);
  return 0;
}
