#!/usr/bin/env bash
# test_sanitize.sh: the sanitizer stage: builds build-san (clang-14, ASan + UBSan, scripts/san_build.sh)
# and runs the fast tests that matter for memory safety under it: the io readers, the C API (misuse,
# core, the C tests), the model loaders' checks, the fuzz reproducers and the NaN-safety of the kernels.
# Any sanitizer report fails the test that raised it. Driver leaks (PoCL, ocl-icd, CLBlast, the LLVM
# inside PoCL) are suppressed by tests/sanitize/lsan.supp, which says why for each.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
TESTS=(test_io_npy test_io_mesh test_io_bvh test_io_config test_io_reader_edges test_capi_misuse test_capi_misuse_table test_capi_core
  test_model_load_checks test_kernels_nan test_fuzz_regressions ctest_capi ctest_capi_handles)
bash scripts/san_build.sh "${TESTS[@]}"
# use_sigaltstack=0: the LLVM inside PoCL installs its own alternate signal stack on the threads that
# compile kernels; ASan's thread teardown then tries to unmap that (malloc'd) stack as its own and aborts
# ("failed to deallocate ... UnsetAlternateSignalStack"): seen on the threads of CapiThreads.*.
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:detect_odr_violation=0:use_sigaltstack=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# PoCL only: Mesa's Rusticl (tested in its own stage) runs Rust threads with their own signal stacks,
# which ASan's thread teardown cannot unmap ("failed to deallocate"), and leaks a context at exit.
pocl_icd=$(grep -l pocl /etc/OpenCL/vendors/*.icd 2>/dev/null | head -1 || true)
[ -n "$pocl_icd" ] && export OCL_ICD_VENDORS="$pocl_icd"
export LSAN_OPTIONS="suppressions=$root/tests/sanitize/lsan.supp:print_suppressions=0"
regex="^($(IFS='|'; echo "${TESTS[*]}"))\$"
cd build-san
ctest --output-on-failure -j2 --timeout 900 -R "$regex"
