// fuzz_obj.cpp: libFuzzer target for Wavefront .obj meshes (io::parse_obj).
#include "fuzz_common.hpp"
#include "io/obj.hpp"

SKIRT_FUZZ_TARGET(obj) {
  skirt_fuzz::guarded(
      [&] { (void)skirt::io::parse_obj(std::string(reinterpret_cast<const char*>(data), size), "fuzz.obj"); });
}
