#!/bin/sh
# The fast path's benchmark (issue 23; docs/PERFORMANCE.md "The fast path"): full-size SD2
# random weights in bf16, CGAL's cow. Side by side in one run:
#   1. the first two views with DPM-Solver++ 20 (the fastest sampler of the paper's method),
#   2. the same two views with --fast --tiny-vae,
#   3. all 10 views with --fast --tiny-vae.
# Each under /usr/bin/time -v (CPU time, peak RSS) with `uptime` before and after, since the
# machine may be shared. Needs about 7 GB of memory and 3 GB of disk in WORK.
#   bench/fast_path.sh BUILD_DIR WORK_DIR
# TEXTURE_FAST_DTYPE=fp32 for a CPU without native bf16 (bf16 is emulated there, and slower).
set -eu
build=${1:?usage: bench/fast_path.sh BUILD_DIR WORK_DIR}
work=${2:?usage: bench/fast_path.sh BUILD_DIR WORK_DIR}
texture="$build/texture"
mkdir -p "$work"
cow="$work/cow.off"
[ -f "$cow" ] || tar xzf /usr/share/doc/libcgal-dev/data.tar.gz -O data/meshes/cow.off >"$cow"
[ -f "$work/sd2d/model_index.json" ] || "$texture" make-tiny-model --kind depth --full-size "$work/sd2d"
[ -f "$work/sd2i/model_index.json" ] || "$texture" make-tiny-model --kind inpaint --full-size --seed 1 "$work/sd2i"
[ -f "$work/taesd/config.json" ] || "$texture" make-tiny-model --kind taesd --full-size "$work/taesd"
export OMP_WAIT_POLICY=PASSIVE
common="--prompt 'a photo of a spotted cow' --depth-model $work/sd2d --inpaint-model $work/sd2i --dtype ${TEXTURE_FAST_DTYPE:-bf16} --turntable-frames 0"

run() {  # NAME ARGS...
  name=$1
  shift
  rm -rf "$work/$name"
  echo "== $name: $*" | tee "$work/$name.log"
  uptime | tee -a "$work/$name.log"
  eval /usr/bin/time -v "$texture" paint "$cow" -o "$work/$name" $common "$@" 2>>"$work/$name.log" >/dev/null
  uptime | tee -a "$work/$name.log"
  grep -E "^paint:|Elapsed|User time|System time|Maximum resident" "$work/$name.log"
}

run dpm20-2views --scheduler dpmsolver++ --steps 20 --stop-after 2
run fast-2views --fast --tiny-vae "$work/taesd" --stop-after 2
run fast-10views --fast --tiny-vae "$work/taesd"
