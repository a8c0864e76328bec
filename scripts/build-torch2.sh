#!/usr/bin/env bash
# Configures and builds texture.cpp against PyTorch's libtorch 2.x (`pip install torch`, see
# scripts/install-torch2.sh) into build-torch2/ ($TEXTURE_TORCH2_BUILD), beside build/ (Debian's
# libtorch 1.13). Every other dependency stays the Debian package. Extra arguments go to cmake.
#
# - libtorch: the wheel's own folder goes first in CMAKE_PREFIX_PATH, so that TorchConfig's
#   find_library() calls find the wheel's libc10 / libtorch and not Debian's in /usr/lib.
# - ABI: the wheel must use the C++11 std::string ABI, as every Debian library does.
# - Run-time paths: CMake puts the wheel's lib/ into the binaries' RPATH; the wheel's libraries find
#   their CUDA libraries, libgomp and MKL (linked in) through their own $ORIGIN RPATHs.
# - CUDA: the default wheel is a CUDA build whose CMake config needs nvcc and the CUDA headers.
#   Without $CUDA_HOME, the toolkit is the folder of PyPI's nvidia-cuda-* wheels (nvidia/cu13),
#   seen through build-torch2/cuda-toolkit/ (links that add the unversioned .so names CMake looks
#   for). This compiles and links the TEXTURE_WITH_CUDA code; nothing needs a GPU to build or test.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${TEXTURE_TORCH2_BUILD:-$here/build-torch2}"
python="${PYTHON:-python3}"
die() { echo "build-torch2: error: $*" >&2; exit 1; }

torch_dir="$("$python" -c 'import os, torch; print(os.path.dirname(torch.__file__))' 2>/dev/null)" ||
  die "$python has no torch: run scripts/install-torch2.sh (or pip install torch)"
read -r torch_version cxx11_abi cuda_version < <("$python" -c \
  'import torch; print(torch.__version__, int(torch._C._GLIBCXX_USE_CXX11_ABI), torch.version.cuda or "-")' 2>/dev/null)
[ "$cxx11_abi" = 1 ] || die "torch $torch_version uses the pre-C++11 std::string ABI; Debian's libraries need the C++11 ABI (torch >= 2.7 wheels, or the cxx11-abi libtorch download)"

cmake_args=(-DCMAKE_PREFIX_PATH="$torch_dir;$torch_dir/share/cmake")
if [ "$cuda_version" != - ]; then
  cuda_root="${CUDA_HOME:-}"
  if [ -z "$cuda_root" ]; then
    major="${cuda_version%%.*}"
    wheel_root="$("$python" -c "
import importlib.util, os
spec = importlib.util.find_spec('nvidia')
for p in (spec.submodule_search_locations if spec else []):
    d = os.path.join(p, 'cu$major')
    if os.path.exists(os.path.join(d, 'bin', 'nvcc')): print(d); break" 2>/dev/null)"
    [ -n "$wheel_root" ] || die "torch $torch_version is a CUDA $cuda_version build and no nvcc was found: run scripts/install-torch2.sh, or set CUDA_HOME to a CUDA $cuda_version toolkit"
    cuda_root="$build/cuda-toolkit"
    rm -rf "$cuda_root"
    mkdir -p "$cuda_root/lib"
    for d in bin include nvvm; do ln -s "$wheel_root/$d" "$cuda_root/$d"; done
    for f in "$wheel_root"/lib/*; do
      name="$(basename "$f")"
      ln -s "$f" "$cuda_root/lib/$name"
      [[ "$name" == *.so.* ]] && ln -sf "$f" "$cuda_root/lib/${name%%.so.*}.so"
    done
  fi
  [ -x "$cuda_root/bin/nvcc" ] || die "$cuda_root/bin/nvcc: not found"
  # TORCH_CUDA_ARCH_LIST: no GPU to detect here; a real one only matters for CUDA sources (none).
  cmake_args+=(-DCUDA_TOOLKIT_ROOT_DIR="$cuda_root" -DCUDAToolkit_ROOT="$cuda_root"
               -DCMAKE_CUDA_COMPILER="$cuda_root/bin/nvcc" -DTORCH_CUDA_ARCH_LIST=9.0)
fi

echo "build-torch2: torch $torch_version (CUDA ${cuda_version}) from $torch_dir into $build"
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${cmake_args[@]}" "$@"
cmake --build "$build" -j "$(nproc)"
