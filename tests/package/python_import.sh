#!/usr/bin/env bash
# python_import.sh: `import skirt` in a fresh venv, with SKIRT_LIBRARY unset, finds libskirt where users
# put it: the venv's own prefix after `cmake --install build --prefix <venv>` (the package is under
# <venv>/lib/python3.x/site-packages), and the package's own folder; with no library anywhere it
# fails listing every place it looked; a wrong SKIRT_LIBRARY is never silently replaced. The venv
# lives outside the build tree, so the build-tree fallback cannot hide a miss.
# Usage: python_import.sh <skirt build dir> <bindings/python folder>
set -euo pipefail
build=$(cd "$1" && pwd)
pkg=$(cd "$2" && pwd)
unset SKIRT_LIBRARY
fail() { echo "FAIL: $*" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/skirt-pyimport.XXXXXX")
trap 'rm -rf "$work"' EXIT
venv=$work/venv
py=$venv/bin/python
python3 -m venv "$venv"
"$py" -m pip install --quiet --disable-pip-version-check numpy "setuptools>=61" wheel
mkdir -p "$work/src-copy"
cp -r "$pkg/pyproject.toml" "$pkg/README.md" "$pkg/skirt" "$work/src-copy/"
"$py" -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation "$work/src-copy"
site=$("$py" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
[ -f "$site/skirt/_find.py" ] || fail "the package is not installed under $site"
cd "$work"  # not the source tree: `import skirt` must take the installed package

# 1. No library anywhere (unless the machine has one on its loader path): a clear error naming the places.
if "$py" -c "import ctypes.util, sys; sys.exit(0 if ctypes.util.find_library('skirt') is None else 1)"; then
  if "$py" -c "import skirt" 2> "$work/err.txt"; then fail "import skirt succeeded without any libskirt"; fi
  grep -q "SKIRT_LIBRARY" "$work/err.txt" || fail "the error does not mention SKIRT_LIBRARY: $(cat "$work/err.txt")"
  grep -qF "$site/skirt/libskirt.so,libskirt.so.0 (the package folder)" "$work/err.txt" || fail "the error does not list the package folder"
  grep -qF "$venv/lib/libskirt.so,libskirt.so.0 (the package's install prefix)" "$work/err.txt" || fail "the error does not list the install prefix"
  grep -q "system loader" "$work/err.txt" || fail "the error does not list the loader path"
fi

# 2. Installed into the venv's prefix: found with no environment variable.
cmake --install "$build" --prefix "$venv" > /dev/null
lib=$(ls "$venv"/lib*/libskirt.so | head -1)
out=$("$py" -c "import sys, skirt; print(skirt.library_version(), sys.modules['skirt._lib'].lib._name)")
[ "$out" = "$(sed -n 's/.*SKIRT_VERSION_STRING "\(.*\)"/\1/p' "$venv/include/skirt.h") $lib" ] ||
  fail "import from the install prefix: '$out' (expected the version and $lib)"

# 3. A wrong SKIRT_LIBRARY is an error naming it, not a silent fallback to the installed library.
if SKIRT_LIBRARY=$work/nowhere/libskirt.so "$py" -c "import skirt" 2> "$work/err.txt"; then
  fail "a wrong SKIRT_LIBRARY was replaced by another library"
fi
grep -q "$work/nowhere/libskirt.so (SKIRT_LIBRARY)" "$work/err.txt" || fail "wrong SKIRT_LIBRARY: $(cat "$work/err.txt")"

# 4. The package's own folder wins over the prefix (a wheel that bundles the library).
cp "$lib" "$site/skirt/libskirt.so"
rm -f "$venv"/lib*/libskirt.so*
out=$("$py" -c "import sys, skirt; print(sys.modules['skirt._lib'].lib._name)")
[ "$out" = "$site/skirt/libskirt.so" ] || fail "package folder: loaded '$out'"
echo "python import test passed"
