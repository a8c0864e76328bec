#!/usr/bin/env bash
# CI's second build (called by scripts/test.sh): installs PyTorch's libtorch 2.x (CUDA-enabled
# wheel + the CUDA compiler pieces), builds build-torch2/ against it (which compiles and links the
# TEXTURE_WITH_CUDA code) and runs the tests that link libtorch there. The torch-free tests are
# the same objects against the same Debian libraries in both builds (ccache hands build/'s
# objects over), so they run once, in build/. Which tests link libtorch is read off the test
# executables themselves (a DT_NEEDED libtorch), so the choice follows the layers as they move.
# Prints the time of each part.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${TEXTURE_TORCH2_BUILD:-$here/build-torch2}"
export TEXTURE_TORCH2_BUILD="$build"
timings=()
timed() {
  local name="$1" t0=$SECONDS
  shift
  "$@"
  timings+=("$name $((SECONDS - t0)) s")
}

timed install "$here/scripts/install-torch2.sh"
timed build "$here/scripts/build-torch2.sh" "$@"

# A CUDA wheel: the TEXTURE_WITH_CUDA code must be in texture-nn, resolved against libc10_cuda.
# (Counts, not `grep -q`: under pipefail, grep -q's early exit fails the pipeline with SIGPIPE.)
if [ -n "$("${PYTHON:-python3}" -c 'import torch; print(torch.version.cuda or "")')" ]; then
  cuda_symbols="$(nm -C --undefined-only "$build/texture-nn" | grep -c 'c10::cuda::' || true)"
  if [ "$cuda_symbols" -eq 0 ]; then
    echo "test-torch2: error: $build/texture-nn has no c10::cuda references: the CUDA paths were not compiled" >&2
    exit 1
  fi
  echo "test-torch2: CUDA paths compiled and linked ($cuda_symbols c10::cuda symbols)"
fi

labels=()
for exe in "$build"/tests/texture_*_tests; do
  if [ "$(readelf -d "$exe" | grep -c 'NEEDED.*\[libtorch' || true)" -gt 0 ]; then
    name="$(basename "$exe")"
    name="${name#texture_}"
    labels+=("${name%_tests}")
  fi
done
[ ${#labels[@]} -gt 0 ] || { echo "test-torch2: error: no test executable in $build/tests links libtorch" >&2; exit 1; }
regex="^($(IFS='|'; echo "${labels[*]}"))\$"
echo "test-torch2: the tests with labels $regex (they link libtorch)"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-$(nproc)}"
timed tests bash -c "cd '$build' && ctest --output-on-failure -j 2 --timeout 1200 -L '$regex'"
echo "test-torch2: times: ${timings[*]}"
