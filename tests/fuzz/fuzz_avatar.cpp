// fuzz_avatar.cpp: libFuzzer target for avatar files (model::Avatar::parse, what Avatar::load runs on a
// file's bytes): the container, the stored config, body spec and meta JSON, and the size checks. The
// first byte chooses whether CRCs are fixed up first (fuzz_common.hpp).
#include "fuzz_common.hpp"
#include "model/avatar.hpp"

SKIRT_FUZZ_TARGET(avatar) {
  skirt_fuzz::guarded(
      [&] { (void)skirt::model::Avatar::parse(skirt_fuzz::fix_binfile_crcs(data, size), "fuzz.avatar"); });
}
