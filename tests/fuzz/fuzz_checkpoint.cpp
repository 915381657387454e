// fuzz_checkpoint.cpp: libFuzzer target for checkpoint files: the binfile container with the checkpoint's
// magic and the section reads the trainer's loader makes (text, ints, floats, the history JSON, which is printed again
// on save).
#include "base/container.hpp"
#include "fuzz_common.hpp"
#include "io/json_config.hpp"

SKIRT_FUZZ_TARGET(checkpoint) {
  static const char kMagic[8] = {'S', 'K', 'I', 'R', 'T', 'C', 'K', 'P'};
  skirt_fuzz::guarded([&] {
    skirt::BinReader r(skirt_fuzz::fix_binfile_crcs(data, size), "fuzz.ckpt", kMagic, 1, "checkpoint");
    for (const char* tag : {"config_hash", "history"}) skirt_fuzz::guarded([&] { (void)r.text(tag); });
    skirt_fuzz::guarded([&] { (void)r.ints("meta"); });
    for (const char* tag : {"params", "state", "adam"}) skirt_fuzz::guarded([&] { (void)r.floats(tag); });
    if (r.has("history"))
      skirt_fuzz::guarded([&] { (void)skirt::io::parse_json(r.text("history"), "fuzz.ckpt: history").dump(); });
  });
}
