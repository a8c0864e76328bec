#!/usr/bin/env bash
# Quick start, command 1: install dependencies, build, and run the main job on the bundled
# example (output in demo-out/).
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
"$here/scripts/install-deps.sh"
"$here/scripts/build.sh"
"$here/build/texture" demo -o "$here/demo-out"
