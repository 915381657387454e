#!/usr/bin/env bash
# san_build.sh: configures and builds build-san, the clang-14 ASan + UBSan build that the sanitizer stage
# (scripts/test_sanitize.sh) and the fuzz targets (scripts/fuzz.sh) share; installs clang-14 and its
# sanitizer and OpenMP runtimes from Debian's archive first (idempotently).
# Usage: scripts/san_build.sh <cmake --build target>...
set -euo pipefail
cd "$(dirname "$0")/.."
# clang-14 with its sanitizer runtimes, and OpenMP's headers for clang (lib/field/diffusion.cpp).
bash scripts/setup.sh clang-14 libclang-rt-14-dev libomp-14-dev >/dev/null
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# Only the tests the sanitizer stage runs are configured (scripts/test_sanitize.sh lists them).
CC=clang-14 CXX=clang++-14 cmake -S . -B build-san -DCMAKE_BUILD_TYPE=Debug -DSKIRT_SANITIZE=ON -DSKIRT_BUILD_FUZZ=ON \
  -DSKIRT_BUILD_BENCH=OFF -DSKIRT_BUILD_EXAMPLES=OFF -DSKIRT_BUILD_TESTS=ON \
  -DSKIRT_TEST_FILTER="^(test_io_|test_capi_misuse$|test_capi_misuse_table$|test_capi_core$|test_model_load_checks$|test_kernels_nan$|test_fuzz_regressions$)" \
  "${launcher[@]}" >/dev/null
cmake --build build-san -j"$(nproc)" --target "$@"
