#!/usr/bin/env bash
# run.sh: installs a built skirt into a temporary prefix, then builds and runs consumers of the
# installed package: the CMake project in this folder (find_package(skirt)) and a C program compiled
# with pkg-config alone. Usage: run.sh <skirt build dir> <scratch dir> [C compiler] [C++ compiler]
set -euo pipefail
build=$1
scratch=$2
cc=${3:-cc}
cxx=${4:-c++}
here=$(cd "$(dirname "$0")" && pwd)
prefix=$scratch/prefix
rm -rf "$scratch"
mkdir -p "$scratch"
cmake --install "$build" --prefix "$prefix" >/dev/null
# The installed CMake files must not name the internal static library.
if grep -rq skirt_core "$prefix"/lib*/cmake/skirt; then
  echo "installed CMake package references skirt_core" >&2
  exit 1
fi
test ! -e "$prefix"/lib*/libskirt_core.a

cmake -S "$here" -B "$scratch/build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" >/dev/null
cmake --build "$scratch/build" -j2 >/dev/null
"$scratch/build/consumer_c"
"$scratch/build/consumer_cpp"

# pkg-config: compile and link with the flags of skirt.pc only (the prefix comes from the .pc's folder).
export PKG_CONFIG_PATH=$(echo "$prefix"/lib*/pkgconfig)
test "$(pkg-config --modversion skirt)" = "$(sed -n 's/.*SKIRT_VERSION_STRING "\(.*\)"/\1/p' "$prefix/include/skirt.h")"
# shellcheck disable=SC2046
"$cc" -std=c99 "$here/consumer.c" -o "$scratch/consumer_pc" $(pkg-config --cflags --libs skirt)
LD_LIBRARY_PATH=$(pkg-config --variable=libdir skirt) "$scratch/consumer_pc"
echo "package test passed"
