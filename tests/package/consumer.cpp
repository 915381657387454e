// consumer.cpp: a C++ host of an installed skirt through the header-only wrapper (skirt.hpp): versions,
// the built-in body, and an error surfacing as skirt::ApiError. Prints "consumer ok" on success.
#include <cstdio>

#include "skirt.hpp"

int main() {
  if (skirt::version() != SKIRT_VERSION_STRING) return 1;
  const skirt::Body body = skirt::Body::procedural();
  try {
    skirt::Dataset::open("/nonexistent/skirt-dataset");
    return 1;
  } catch (const skirt::ApiError& e) {
    if (e.status() == SKIRT_OK) return 1;
  }
  std::printf("consumer ok: skirt %s, body %d joints\n", skirt::version().c_str(), body.num_joints());
  return body.num_joints() == 24 ? 0 : 1;
}
