// fuzz_field.cpp: libFuzzer target for the LBS-field cache file (field::parse_field_file); the first
// byte chooses whether the container's CRCs are fixed up (fuzz_common.hpp), so the sections get parsed.
#include "field/field_file.hpp"
#include "fuzz_common.hpp"

SKIRT_FUZZ_TARGET(field) {
  skirt_fuzz::guarded([&] {
    const std::vector<unsigned char> b = skirt_fuzz::fix_binfile_crcs(data, size);
    (void)skirt::field::parse_field_file(b.data(), b.size(), "fuzz.field");
  });
}
