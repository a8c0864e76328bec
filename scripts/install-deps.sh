#!/usr/bin/env bash
# Installs everything texture.cpp needs on a fresh Debian 12 machine (run as root or with sudo).
# Every dependency is a Debian package, except the Khronos glTF validator (npm, test only).
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git
  libtorch-dev          # networks + autograd (diffusion, projection's Adam path, training)
  libopenblas0-pthread  # without it libtorch falls back to reference BLAS (~25x slower fp32 GEMM)
  libassimp-dev         # OBJ / PLY / OFF / STL / glTF / GLB import
  libeigen3-dev         # geometry and sparse solvers (LSCM, Laplacian)
  libspectra-dev        # shift-invert eigen solver (spectral augmentation)
  libstb-dev            # PNG / JPEG in, PNG out
  libexif-dev           # EXIF orientation of photos (image/photo_orientation.h)
  nlohmann-json3-dev    # configs, glTF JSON, safetensors headers
  libcli11-dev          # command line
  libyaml-cpp-dev       # YAML configs
  libicu-dev            # Unicode classes / NFC for the CLIP tokenizer
  zlib1g-dev            # gzip (OpenAI CLIP vocabulary), used through assimp's zlib too
  libgtest-dev libgmock-dev libbenchmark-dev  # tests and benchmarks
  clang libclang-rt-14-dev  # libFuzzer targets
  libcgal-demo          # real meshes (data/meshes) for integration tests and benchmarks
  python3 python3-numpy python3-pil  # the checkers in tests/tools
  nodejs npm            # the Khronos glTF validator (npm package gltf-validator)
  libjs-three           # three.js r111 + OrbitControls, embedded into RUN/report.html (report/)
  libjs-chart.js        # Chart.js, the loss curve of `texture learn`'s report
  chromium              # headless browser test of the report page (tests/report/report_browser_test.cpp)
  slurm-wlm munge       # a one-node Slurm for `texture batch submit`'s test (scripts/slurm/start.sh)
  blender python3-pip   # the Blender add-on's tests (tests/blender/): Debian's Blender 3.4, and pip for PyPI's bpy
  assimp-testmodels     # glTF files from other exporters (tests/io/mesh_files_elsewhere_test.cpp)
)

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  # nodejs/npm may already come from another source; do not fight it.
  if command -v node >/dev/null && command -v npm >/dev/null; then
    filtered=()
    for p in "${missing[@]}"; do [[ "$p" == nodejs || "$p" == npm ]] || filtered+=("$p"); done
    missing=("${filtered[@]}")
  fi
  if [ ${#missing[@]} -gt 0 ]; then
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
fi

# The glTF validator, installed into the source tree's ignored tools folder.
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ ! -f "$here/.tools/node_modules/gltf-validator/package.json" ]; then
  echo "install-deps: installing the Khronos glTF validator (npm gltf-validator)"
  mkdir -p "$here/.tools"
  (cd "$here/.tools" && npm install --silent --no-audit --no-fund gltf-validator@2.0.0-dev.3.10 >/dev/null) ||
    echo "install-deps: warning: could not install gltf-validator; GLB validation tests will fail"
fi
# PyPI's bpy (the newest Blender as a Python module, for Debian's Python 3.11), into the source
# tree's ignored tools folder: the Blender add-on's tests run in it and in Debian's blender.
if [ ! -f "$here/.tools/bpy/bpy/__init__.py" ]; then
  echo "install-deps: installing PyPI's bpy 5.0.1 into .tools/bpy (about 370 MB; tests/blender/)"
  python3 -m pip install --quiet --no-warn-script-location --target "$here/.tools/bpy" bpy==5.0.1 ||
    echo "install-deps: warning: could not install bpy; the blender_addon_bpy test will fail under CI"
fi
echo "install-deps: done"
