#!/usr/bin/env bash
# Quick start, command 2 (and what CI runs): install dependencies, build, run the whole test
# suite, then a short libFuzzer run of the mesh loader and the safetensors reader.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-$(nproc)}"
(cd "$here/build" && ctest --output-on-failure -j 2 --timeout 1200)
if [ -x "$here/scripts/fuzz.sh" ]; then "$here/scripts/fuzz.sh" 30; fi
