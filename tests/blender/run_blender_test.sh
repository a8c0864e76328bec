#!/usr/bin/env bash
# ctest runner of tests/blender/addon_test.py in one real headless Blender:
#   run_blender_test.sh blender|bpy TEXTURE_BINARY ADDON_ZIP WORK_DIR [SCRIPT (addon_test.py)]
# blender: Debian's `blender` (3.4) as `blender -b --factory-startup --python-exit-code 1 -P`;
# bpy: PyPI's bpy module (the newest Blender) from .tools/bpy (scripts/install-deps.sh) in
# python3. A missing Blender skips (exit 77, with the reason) and fails under CI=true.
set -uo pipefail
kind=$1 texture=$2 zip=$3 work=$4 script=${5:-addon_test.py}
here="$(cd "$(dirname "$0")" && pwd)"
source_dir="$(cd "$here/../.." && pwd)"

missing() {
  if [ "${CI:-}" = "true" ]; then
    echo "FAIL: $1 is missing, and CI=true requires it (scripts/install-deps.sh installs it)"
    exit 1
  fi
  echo "SKIP: $1 is missing (scripts/install-deps.sh installs it)"
  exit 77
}

rm -rf "$work" && mkdir -p "$work/user"
# A private Blender user folder: the test installs the add-on there, never into ~/.config.
export BLENDER_USER_CONFIG="$work/user/config" BLENDER_USER_SCRIPTS="$work/user/scripts"
export BLENDER_USER_DATAFILES="$work/user/datafiles" BLENDER_USER_EXTENSIONS="$work/user/extensions"
args=(-- --texture "$texture" --zip "$zip" --work "$work")
case "$kind" in
  blender)
    command -v blender >/dev/null 2>&1 || missing "blender (Debian package)"
    exec blender -b --factory-startup --python-exit-code 1 -P "$here/$script" "${args[@]}"
    ;;
  bpy)
    export PYTHONPATH="$source_dir/.tools/bpy${PYTHONPATH:+:$PYTHONPATH}"
    /usr/bin/python3 -c "import bpy" >/dev/null 2>&1 || missing "the bpy module (pip bpy in .tools/bpy)"
    exec /usr/bin/python3 "$here/$script" "${args[@]}"
    ;;
  *)
    echo "usage: $0 blender|bpy TEXTURE ZIP WORK_DIR" >&2
    exit 2
    ;;
esac
