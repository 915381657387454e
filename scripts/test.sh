#!/usr/bin/env bash
# test.sh: the whole test suite: installs dependencies, builds everything, runs ctest (C++, C and
# Python tests) on the default OpenCL device (PoCL's CPU device on a machine without a GPU), then the
# sanitizer stage (ASan + UBSan) and the fuzz smoke run.
# Usage: scripts/test.sh [--sanitize]   (--sanitize: only the sanitizer stage, scripts/test_sanitize.sh)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "--sanitize" ]; then
  exec bash scripts/test_sanitize.sh
fi
bash scripts/build.sh -DSKIRT_BUILD_TESTS=ON -DSKIRT_ROOMS="runtime;io;nn;geometry;body;field;model;synth;render" -DSKIRT_TEST_FILTER=""
(cd build && ctest --output-on-failure -j2 --timeout 1200)
# Sanitizer stage: the memory-safety tests under ASan + UBSan in build-san (clang-14).
bash scripts/test_sanitize.sh
# Fuzz smoke: every libFuzzer target for 20 s in build-san; fails on any crash, leak or timeout.
bash scripts/fuzz.sh --smoke
