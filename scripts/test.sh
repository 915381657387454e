#!/usr/bin/env bash
# test.sh: the whole test suite: installs dependencies, builds everything, runs ctest (C++, C and
# Python tests) on the default OpenCL device (PoCL's CPU device on a machine without a GPU).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh -DSKIRT_BUILD_TESTS=ON -DSKIRT_ROOMS="runtime;io;nn;geometry;body;field;mesh;model;synth;render" -DSKIRT_TEST_FILTER=""
cd build
ctest --output-on-failure -j2 --timeout 1200
