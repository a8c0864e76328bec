#!/usr/bin/env bash
# Quick start, command 2 (and what CI runs): install dependencies, build, run the whole test
# suite, then a short libFuzzer run of the mesh loader and the safetensors reader, then the same
# suite's libtorch tests against pip's libtorch 2.x (below).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-$(nproc)}"
# A one-node Slurm for `texture batch submit`'s test (tests/cli/batch_slurm_test.cpp), stopped on exit.
if slurm_env="$("$here/scripts/slurm/start.sh")"; then eval "$slurm_env"; trap '"$here/scripts/slurm/stop.sh"' EXIT; fi
(cd "$here/build" && ctest --output-on-failure -j 2 --timeout 1200)
if [ -x "$here/scripts/fuzz.sh" ]; then "$here/scripts/fuzz.sh" 30; fi
# The second build, against pip's libtorch 2.x with the CUDA paths compiled and linked
# (build-torch2/; scripts/test-torch2.sh: a few GB of wheels from PyPI, then the tests that link
# libtorch). TEXTURE_TEST_TORCH2=0 skips it (e.g. offline).
if [ "${TEXTURE_TEST_TORCH2:-1}" != 0 ]; then
  "$here/scripts/test-torch2.sh"
else
  echo "test: TEXTURE_TEST_TORCH2=0: the libtorch 2.x build and its tests were skipped"
fi
