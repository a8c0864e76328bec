#!/usr/bin/env bash
# The installed library as a user gets it (ctest -R install_package): `cmake --install` of BUILD
# into a fresh prefix, examples/api configured out of tree with find_package(texture CONFIG) and
# built against it, its program run on the bundled vase; the torch-free library and program load
# no libtorch (ldd), and <texture/texture.h> includes no libtorch or Eigen header.
#   scripts/test-install.sh BUILD
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:?usage: test-install.sh BUILD}" && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/texture-install.XXXXXX")"
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"

cmake --install "$build" --prefix "$prefix" >/dev/null
test -f "$prefix/include/texture/texture.h"
test -f "$prefix/lib/cmake/texture/textureConfig.cmake"

# The header alone: every file it includes, none of them libtorch's or Eigen's.
echo '#include <texture/texture.h>' >"$work/header.cpp"
c++ -std=c++17 -M -I "$prefix/include" "$work/header.cpp" >"$work/header.deps"
if grep -Ei '/(torch|ATen|c10|eigen3?)/' "$work/header.deps"; then
  echo "test-install: <texture/texture.h> includes the headers above" >&2
  exit 1
fi

cmake -S "$here/examples/api" -B "$work/examples" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/examples" >/dev/null
program="$work/examples/unwrap_and_render"
for binary in "$program" "$prefix/lib/libtexture_geometry.so"; do
  if ldd "$binary" | grep -E 'libtorch|libc10'; then
    echo "test-install: $binary loads libtorch" >&2
    exit 1
  fi
done

mkdir -p "$work/out"
"$program" "$here/examples/vase.obj" "$work/out"
for f in view0.png mask0.png mesh.glb; do test -s "$work/out/$f"; done
echo "test-install: ok ($prefix)"
