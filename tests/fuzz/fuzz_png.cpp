// fuzz_png.cpp: libFuzzer target for PNG images (io::decode_png over libpng, what io::read_png runs).
#include "fuzz_common.hpp"
#include "io/png.hpp"

SKIRT_FUZZ_TARGET(png) {
  skirt_fuzz::guarded([&] { (void)skirt::io::decode_png(data, size, "fuzz.png"); });
}
