#!/usr/bin/env bash
# The installed library as a user gets it (ctest -R install_package): `cmake --install` of BUILD
# into a fresh prefix, examples/api configured out of tree with find_package(texture CONFIG) and
# built against it, its programs run on the bundled vase (the painting one with tiny models); the
# torch-free library and program load no libtorch (ldd), and <texture/texture.h> includes no
# libtorch or Eigen header.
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

# Painting through texture::texture, with the installed CLI's tiny random-weight models: two
# views at 128 px, 20 steps.
"$prefix/bin/texture" make-tiny-model --kind depth "$work/depth" >/dev/null
"$prefix/bin/texture" make-tiny-model --kind inpaint --seed 1 "$work/inpaint" >/dev/null
cat >"$work/small.json" <<'JSON'
{"camera": {"render_size": 128, "views": [{"azimuth_deg": 0, "polar_deg": 60, "radius": 1.5},
                                          {"azimuth_deg": 180, "polar_deg": 60, "radius": 1.5}]},
 "crop": {"image_size": 64}, "atlas": {"texture_size": 64},
 "guide": {"num_inference_steps": 20, "dtype": "fp32"}}
JSON
OMP_WAIT_POLICY=PASSIVE "$work/examples/paint_with_progress" "$here/examples/vase.obj" "$work/run" "a glazed vase" \
  "$work/depth" "$work/inpaint" "$work/small.json" 2>"$work/paint.log"
grep -Eq "view 2/2  step +([0-9]+)/\1" "$work/paint.log" || { cat "$work/paint.log" >&2; exit 1; }
test -s "$work/run/texture.png"
echo "test-install: ok ($prefix)"
