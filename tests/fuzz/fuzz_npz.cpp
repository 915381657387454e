// fuzz_npz.cpp: libFuzzer target for .npz archives: the zip reader (stored, deflated, zip64) and the
// .npy entries in it (io::parse_npz, what io::read_npz runs on a file's bytes).
#include "fuzz_common.hpp"
#include "io/npy.hpp"

SKIRT_FUZZ_TARGET(npz) {
  skirt_fuzz::guarded([&] {
    std::vector<std::string> skipped;
    for (const auto& [key, a] : skirt::io::parse_npz(data, size, "fuzz.npz", &skipped)) (void)a.to_double();
  });
}
