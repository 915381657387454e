#!/usr/bin/env bash
# test.sh: the whole test suite: installs dependencies, builds everything, runs ctest (C++, C and
# Python tests) on the default OpenCL device (PoCL's CPU device on a machine without a GPU), then the
# device tests on Mesa's Rusticl. Usage: scripts/test.sh [--sanitize]
#   --sanitize: only the sanitizer stage (scripts/test_sanitize.sh: ASan + UBSan in build-san); the fuzz
#   targets run with scripts/fuzz.sh. Neither is part of the default run yet (see the README's Testing).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  exec bash scripts/test_sanitize.sh
fi
bash scripts/build.sh -DSKIRT_BUILD_TESTS=ON -DSKIRT_ROOMS="runtime;io;nn;geometry;body;field;mesh;model;synth;render" -DSKIRT_TEST_FILTER=""
(cd build && ctest --output-on-failure -j2 --timeout 1200)
# A second OpenCL platform: the device tests on Mesa's Rusticl (llvmpipe); skips where it offers no device.
bash scripts/test_rusticl.sh
