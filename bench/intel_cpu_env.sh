#!/usr/bin/env bash
# bench/intel_cpu_env.sh DIR: Intel's OpenCL CPU runtime as a second CPU platform for skirt.
#
# Installs PyPI's intel-opencl-rt (with tbb and intel-cmplr-lib-rt) into the venv DIR/venv (once; an
# existing one that has libintelocl.so is left as it is), writes DIR/vendors/ with an ICD file for it
# plus copies of the system's ICD files (/etc/OpenCL/vendors), so PoCL stays visible beside it, and
#   - run (`bash bench/intel_cpu_env.sh DIR`): prints the `export` lines to use, or
#   - sourced (`source bench/intel_cpu_env.sh DIR`): exports them into the calling shell.
# Then `SKIRT_PLATFORM=intel ./build/examples/skirt info` shows the Intel device, and SKIRT_PLATFORM=portable
# PoCL's: the loader lists platforms in its directory's order, so name one rather than rely on the first.
# The venv's lib/ also holds Intel's copy of the Khronos ICD loader (libOpenCL.so.1), which LD_LIBRARY_PATH
# puts in place of the system's; it reads OCL_ICD_VENDORS the same way.
# Bench-only: no library or test depends on it. INTEL_OPENCL_RT_VERSION=x.y.z pins the runtime.

intel_cpu_env_main() {
    local dir=${1:-}
    if [ -z "$dir" ]; then
        echo "usage: intel_cpu_env.sh DIR" >&2
        return 2
    fi
    mkdir -p "$dir" || return 1
    dir=$(cd "$dir" && pwd) || return 1
    local venv="$dir/venv" py="$dir/venv/bin/python" here
    here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd) || return 1

    local lib=""
    [ -d "$venv/lib" ] && lib=$(find "$venv" -name libintelocl.so -print -quit 2>/dev/null)
    if [ -z "$lib" ]; then
        # shellcheck source=bench/venv_common.sh
        source "$here/venv_common.sh"
        [ -x "$py" ] || make_venv intel_cpu_env "$venv" >&2 || return 1
        local spec=intel-opencl-rt
        [ -n "${INTEL_OPENCL_RT_VERSION:-}" ] && spec="intel-opencl-rt==$INTEL_OPENCL_RT_VERSION"
        "$py" -m pip install --quiet --no-cache-dir "$spec" tbb intel-cmplr-lib-rt >&2 || return 1
        lib=$(find "$venv" -name libintelocl.so -print -quit 2>/dev/null)
        if [ -z "$lib" ]; then
            echo "intel_cpu_env: no libintelocl.so in $venv after installing intel-opencl-rt" >&2
            return 1
        fi
    fi
    local libdir
    libdir=$(dirname "$lib")

    # OCL_ICD_VENDORS replaces /etc/OpenCL/vendors, so the system's ICD files are copied beside ours.
    mkdir -p "$dir/vendors" || return 1
    rm -f "$dir/vendors"/*.icd
    local f
    for f in /etc/OpenCL/vendors/*.icd; do
        [ -e "$f" ] && cp "$f" "$dir/vendors/"
    done
    echo "$lib" >"$dir/vendors/zz-intel-cpu.icd"

    local ld="$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    case ":${LD_LIBRARY_PATH:-}:" in *":$libdir:"*) ld=$LD_LIBRARY_PATH ;; esac
    if [ "${_intel_cpu_env_sourced:-0}" = 1 ]; then
        export OCL_ICD_VENDORS="$dir/vendors" LD_LIBRARY_PATH="$ld"
        echo "intel_cpu_env: OCL_ICD_VENDORS=$OCL_ICD_VENDORS, $libdir on LD_LIBRARY_PATH" >&2
    else
        printf 'export OCL_ICD_VENDORS=%q\nexport LD_LIBRARY_PATH=%q\n' "$dir/vendors" "$ld"
    fi
}

if [ "${BASH_SOURCE[0]}" != "$0" ]; then
    _intel_cpu_env_sourced=1
    intel_cpu_env_main "$@"
    _intel_cpu_env_rc=$?
    unset _intel_cpu_env_sourced
    unset -f intel_cpu_env_main make_venv
    # shellcheck disable=SC2317  # return when sourced
    return $_intel_cpu_env_rc
else
    set -uo pipefail
    intel_cpu_env_main "$@"
    exit $?
fi
