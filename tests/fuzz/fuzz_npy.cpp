// fuzz_npy.cpp: libFuzzer target for .npy blobs (io::parse_npy and the conversions readers apply).
#include "fuzz_common.hpp"
#include "io/npy.hpp"

SKIRT_FUZZ_TARGET(npy) {
  skirt_fuzz::guarded([&] {
    const auto a = skirt::io::parse_npy(data, size, "fuzz.npy");
    (void)a.descr();
    (void)a.to_float();
    skirt_fuzz::guarded([&] { (void)a.to_int32(); });
  });
}
