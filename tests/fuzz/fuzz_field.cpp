// fuzz_field.cpp: libFuzzer target for the LBS-field cache file (field::parse_field_file).
#include "field/field_file.hpp"
#include "fuzz_common.hpp"

SKIRT_FUZZ_TARGET(field) {
  skirt_fuzz::guarded([&] { (void)skirt::field::parse_field_file(data, size, "fuzz.field"); });
}
