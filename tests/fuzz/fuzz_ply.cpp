// fuzz_ply.cpp: libFuzzer target for PLY files (ascii, binary little- and big-endian; io::parse_ply).
#include "fuzz_common.hpp"
#include "io/ply.hpp"

SKIRT_FUZZ_TARGET(ply) {
  skirt_fuzz::guarded([&] { (void)skirt::io::parse_ply(data, size, "fuzz.ply"); });
}
