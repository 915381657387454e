#!/usr/bin/env bash
# test_rusticl.sh: the device tests on a second OpenCL platform, Mesa's Rusticl on llvmpipe (Debian's
# mesa-opencl-icd), selected by platform name (SKIRT_PLATFORM=rusticl). Installs the ICD idempotently,
# builds the tests if needed, skips (exit 0, with a message) when Rusticl offers no device here, and
# fails when a test fails. Tests whose sizes make Rusticl's untuned GEMM too slow are left to PoCL.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! dpkg-query -W -f='${Status}' mesa-opencl-icd 2>/dev/null | grep -q "install ok installed"; then
  echo "[rusticl] installing mesa-opencl-icd"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends mesa-opencl-icd
fi

[ -f build/CTestTestfile.cmake ] && [ -x build/examples/skirt ] ||
  bash scripts/build.sh -DSKIRT_BUILD_TESTS=ON -DSKIRT_ROOMS="runtime;io;nn;geometry;body;field;model;synth;render" \
    -DSKIRT_TEST_FILTER=""

export RUSTICL_ENABLE=llvmpipe SKIRT_PLATFORM=rusticl
unset SKIRT_DEVICE
if ! probe=$(timeout 120 build/examples/skirt info --no-selftest 2>&1); then
  echo "[rusticl] SKIPPED: Rusticl offers no OpenCL device on this machine (RUSTICL_ENABLE=llvmpipe):"
  echo "$probe" | sed 's/^/[rusticl]   /'
  exit 0
fi
echo "$probe" | grep '^selected:' | sed 's/^/[rusticl] /'

# Every test here passes on Rusticl or skips with the reason (GTEST_SKIP); the sizes are the tests' own.
# Left to PoCL: test_gemm (47,911-point GEMMs), test_nn_nets, test_model_*, test_capi_* and the CLI,
# which train or run the networks at sizes Rusticl's untuned CLBlast GEMM (~3 GFLOP/s) makes too slow.
tests="test_runtime|test_kernels_compile|test_gemm_cpu|test_geometry_nn|test_geometry_loss|test_body_pose"
tests+="|test_field_query|test_nn"
start=$(date +%s)
status=0
(cd build && ctest -R "^(${tests})\$" --output-on-failure --timeout 600) || status=$?
# Skips are reasons, not silence: list each skipped test with its message.
grep -h -A1 ': Skipped$' build/Testing/Temporary/LastTest.log 2>/dev/null | grep -v '^--$' | awk '!seen[$0]++' |
  sed 's/^/[rusticl] /' || true
echo "[rusticl] $(($(date +%s) - start)) s"
exit "$status"
