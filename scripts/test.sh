#!/usr/bin/env bash
# test.sh: the whole test suite, what CI runs: installs dependencies, builds everything, runs ctest (C++, C
# and Python tests) on the default OpenCL device (PoCL's CPU device on a machine without a GPU), the device
# tests on Mesa's Rusticl, the sanitizer stage (ASan + UBSan build of the memory-safety tests) and the
# fuzz smoke step (every libFuzzer target for a few seconds). Usage: scripts/test.sh [--sanitize | --fuzz]
#   --sanitize: only the sanitizer stage (scripts/test_sanitize.sh, in build-san)
#   --fuzz:     only the fuzz smoke step (scripts/fuzz.sh --smoke; longer runs: scripts/fuzz.sh --runs N)
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-}" in
  --sanitize) exec bash scripts/test_sanitize.sh ;;
  --fuzz) exec bash scripts/fuzz.sh --smoke ;;
  "") ;;
  *) echo "test.sh: unknown option $1 (use --sanitize or --fuzz, or nothing for the whole suite)" >&2; exit 2 ;;
esac
bash scripts/build.sh -DSKIRT_BUILD_TESTS=ON -DSKIRT_ROOMS="runtime;io;nn;geometry;body;field;mesh;model;synth;render" -DSKIRT_TEST_FILTER=""
(cd build && ctest --output-on-failure -j2 --timeout 1200)
# A second OpenCL platform: the device tests on Mesa's Rusticl (llvmpipe); skips where it offers no device.
bash scripts/test_rusticl.sh
# Memory safety: the sanitizer build of the readers' and the C API's tests, then every fuzz target briefly.
bash scripts/test_sanitize.sh
bash scripts/fuzz.sh --smoke
