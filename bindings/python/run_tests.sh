#!/usr/bin/env bash
# run_tests.sh: the Python side of ctest. Creates (once) a virtual environment under the build folder
# with numpy and pytest (from PyPI, or the system's when installed: --system-site-packages), installs
# this package into it with pip (from a copy, so the source tree stays clean), then runs one step.
# Usage: run_tests.sh <build dir> setup | pytest [pytest args...] | example <script> [args...]
#        run_tests.sh <build dir> cluster [pytest args...]   (installs ray into the venv once, then runs
#        cluster_tests/: a local Ray cluster started and stopped by the test)
set -euo pipefail
build=$(cd "$1" && pwd)
step=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
venv=$build/python-venv
py=$venv/bin/python
export SKIRT_LIBRARY=${SKIRT_LIBRARY:-$build/lib/libskirt.so}

case $step in
  setup)
    if [ ! -f "$venv/.skirt-ready" ]; then
      rm -rf "$venv"
      python3 -m venv --system-site-packages "$venv"
      "$py" -m pip install --quiet --disable-pip-version-check numpy pytest "setuptools>=61" wheel
      touch "$venv/.skirt-ready"
    fi
    # Reinstalled every run (seconds): picks up changes in the package sources.
    src=$build/python-src
    rm -rf "$src"
    mkdir -p "$src"
    cp -r "$here/pyproject.toml" "$here/README.md" "$here/skirt" "$src/"
    "$py" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation --force-reinstall "$src"
    rm -rf "$src"
    "$py" -c "import skirt; print('skirt', skirt.__version__, 'from', skirt.__file__, 'lib', skirt.library_version())"
    ;;
  pytest)
    # Run from the build folder so `import skirt` finds the installed package, not the source folder.
    cd "$build"
    exec "$py" -m pytest -q -p no:cacheprovider "$here/tests" "$@"
    ;;
  example)
    cd "$build"
    exec "$py" "$@"
    ;;
  cluster)
    if [ ! -f "$venv/.ray-ready" ]; then
      "$py" -m pip install --quiet --disable-pip-version-check "ray>=2.9"
      touch "$venv/.ray-ready"
    fi
    cd "$build"
    exec "$py" -m pytest -q -p no:cacheprovider "$here/cluster_tests" "$@"
    ;;
  *)
    echo "run_tests.sh: unknown step '$step' (setup, pytest, example, cluster)" >&2
    exit 2
    ;;
esac
