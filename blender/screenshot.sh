#!/usr/bin/env bash
# Makes docs/images/blender-panel.png: Debian's Blender in a real window (Xvfb), the add-on's
# panel while it paints CGAL's cow with tiny random-weight models (so the colours are noise).
#   blender/screenshot.sh [BUILD_DIR]      (apt: blender xvfb twm xdotool imagemagick libcgal-demo)
# Blender takes mouse clicks only from a focused window, so a window manager (twm) runs too.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$(cd "${1:-$here/../build}" && pwd)"
texture="$build/texture"
out="$here/../docs/images/blender-panel.png"
work="$(mktemp -d)"
display=:$((90 + RANDOM % 100))
xvfb_pid="" wm_pid="" blender_pid=""
cleanup() {
  [ -n "$blender_pid" ] && kill "$blender_pid" 2>/dev/null || true
  [ -n "$wm_pid" ] && kill "$wm_pid" 2>/dev/null || true
  [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$work" data/meshes/cow.off
"$texture" unwrap "$work/data/meshes/cow.off" -o "$work/cow_uv.obj" --resolution 512 >/dev/null
"$texture" make-tiny-model --kind depth "$work/models/depth" >/dev/null
"$texture" make-tiny-model --kind inpaint --seed 1 "$work/models/inpaint" >/dev/null
echo '{"camera": {"render_size": 256}, "crop": {"image_size": 64}, "guide": {"num_inference_steps": 30, "dtype": "fp32"}}' \
  >"$work/screenshot.json"

export BLENDER_USER_CONFIG="$work/user/config" BLENDER_USER_SCRIPTS="$work/user/scripts"
blender -b --factory-startup --python-expr \
  "import bpy; bpy.context.preferences.view.show_splash = False; bpy.ops.wm.save_userpref()" >/dev/null
Xvfb "$display" -screen 0 1600x900x24 >/dev/null 2>&1 &
xvfb_pid=$!
sleep 2
export DISPLAY="$display"
printf 'RandomPlacement\nNoTitle\nUsePPosition "on"\n' >"$work/twmrc"
twm -f "$work/twmrc" >/dev/null 2>&1 &
wm_pid=$!
blender -P "$here/screenshot.py" -- --zip "$build/texture_cpp.zip" --work "$work" >"$work/blender.log" 2>&1 &
blender_pid=$!

wait_for() {
  for _ in $(seq 1 600); do
    [ -e "$work/$1" ] && return 0
    kill -0 "$blender_pid" 2>/dev/null || { cat "$work/blender.log"; echo "screenshot: Blender quit" >&2; exit 1; }
    sleep 0.5
  done
  echo "screenshot: timed out waiting for $1" >&2
  exit 1
}
wait_for ui.json
# The sidebar's tab strip is its right edge; texture.cpp is the fourth tab (Item, Tool, View).
read -r x y < <(python3 -c "
import json; u = json.load(open('$work/ui.json'))
print(u['x'] + u['width'] - 10, u['window_height'] - (u['y'] + u['height']) + 170)")
sleep 1
xdotool search --name Blender windowfocus
echo "screenshot: clicking the texture.cpp tab at $x,$y ($(cat "$work/ui.json"))"
xdotool mousemove "$x" "$y"
sleep 0.5
xdotool mousedown 1
sleep 0.2
xdotool mouseup 1
sleep 1
xdotool mousemove 500 450
touch "$work/clicked"
wait_for ready
import -window root "$work/full.png"
touch "$work/quit"
mkdir -p "$(dirname "$out")"
convert "$work/full.png" -strip "$out"
echo "wrote $out"
