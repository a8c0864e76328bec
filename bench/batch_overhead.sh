#!/usr/bin/env bash
# What `texture batch run` costs and saves per item (docs/BATCH.md "Overhead"):
#   1. 8 items in one `texture batch run` against the same 8 as 8 `texture paint` processes,
#      with tiny random-weight models so that painting is short and the overhead shows;
#      per run: wall, user+sys CPU, and the painting time the runs' summary.json report.
#   2. The model load time at full size (random weights of SD2's sizes, `make-tiny-model
#      --full-size`, fp16 on disk): `texture paint --stop-after 0` loads the models and stops
#      before the first view, in bf16 ($TEXTURE_BENCH_DTYPES="bf16 fp32" for both). Needs about
#      6 GB of memory in bf16 (11 GB in fp32) and 6 GB of disk.
# Usage: bench/batch_overhead.sh [BUILD_DIR] [WORK_DIR] [--no-full-size]
set -euo pipefail
build="$(cd "${1:-build}" && pwd)"
work="${2:-$(mktemp -d /tmp/texture-batch-bench.XXXXXX)}"
full_size=1
[ "${3:-}" = "--no-full-size" ] && full_size=0
texture="$build/texture"
mkdir -p "$work"
cd "$work"
export OMP_WAIT_POLICY="${OMP_WAIT_POLICY:-PASSIVE}"

tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz data/meshes/cow.off
[ -d tiny/depth ] || "$texture" make-tiny-model --kind depth tiny/depth >/dev/null
[ -d tiny/inpaint ] || "$texture" make-tiny-model --kind inpaint --seed 1 tiny/inpaint >/dev/null
cat > fast.json <<'JSON'
{"camera": {"render_size": 128}, "crop": {"image_size": 64}, "atlas": {"texture_size": 64},
 "guide": {"num_inference_steps": 20, "dtype": "fp32"}}
JSON
flags=(--config fast.json --views "0,60,1.5;180,60,1.5" --turntable-frames 2 --no-view-images --quiet
       --depth-model tiny/depth --inpaint-model tiny/inpaint)
: > m.jsonl
for i in 1 2 3 4 5 6 7 8; do
  echo "{\"id\": \"cow$i\", \"mesh\": \"data/meshes/cow.off\", \"prompt\": \"a cow, take $i\", \"seed\": $i}" >> m.jsonl
done

# Prints "WALL CPU" (seconds; CPU = user + sys of the command and its children) of a command.
TIMEFORMAT='%R %U %S'
timed() {
  local t
  t=$( { time "$@" >/dev/null 2>>"$work/bench.log"; } 2>&1 )
  awk '{printf "%.2f %.2f\n", $1, $2 + $3}' <<< "$t"
}
# Painting seconds recorded in the runs' summary.json (the paint loop, models already loaded).
painting_seconds() {
  python3 -c 'import json, sys; print("%.2f" % sum(json.load(open(p))["seconds"] for p in sys.argv[1:]))' "$@"
}
load_seconds() {  # "loaded in X s" of a paint's model description
  grep -o 'loaded in [0-9.]* s' "$1" | awk '{s += $3} END {printf "%.2f\n", s}'
}

echo "load before: $(uptime)"
rm -rf batch-out paint-out bench.log
read -r batch_wall batch_cpu < <(timed "$texture" batch run m.jsonl -o batch-out "${flags[@]}")
batch_paint=$(painting_seconds batch-out/items/*/summary.json)
read -r paint_wall paint_cpu < <(timed bash -c '
  for i in 1 2 3 4 5 6 7 8; do
    "$0" paint data/meshes/cow.off --prompt "a cow, take $i" --seed $i -o paint-out/cow$i "${@}" || exit 1
  done' "$texture" "${flags[@]}")
paint_paint=$(painting_seconds paint-out/*/summary.json)
for i in 1 2 3 4 5 6 7 8; do
  cmp -s batch-out/items/cow$i/texture.png paint-out/cow$i/texture.png || echo "cow$i: textures differ!"
done
echo "load after: $(uptime)"
echo
echo "| 8 tiny items | wall s | CPU s (user+sys) | painting s (summary.json) | wall - painting, per item |"
echo "|---|---|---|---|---|"
awk -v w="$batch_wall" -v c="$batch_cpu" -v p="$batch_paint" \
  'BEGIN {printf "| one `batch run` | %.1f | %.1f | %.1f | %.2f |\n", w, c, p, (w - p) / 8}'
awk -v w="$paint_wall" -v c="$paint_cpu" -v p="$paint_paint" \
  'BEGIN {printf "| 8 `paint` processes | %.1f | %.1f | %.1f | %.2f |\n", w, c, p, (w - p) / 8}'

if [ "$full_size" = 1 ]; then
  echo
  echo "memory: $(free -g | awk '/Mem:/ {print $7}') GiB available"
  [ -d full/depth ] || "$texture" make-tiny-model --kind depth --full-size full/depth >/dev/null
  [ -d full/inpaint ] || "$texture" make-tiny-model --kind inpaint --full-size --seed 1 full/inpaint >/dev/null
  for dtype in ${TEXTURE_BENCH_DTYPES:-bf16}; do
    rm -rf "full-load-$dtype"
    read -r load_wall load_cpu < <(timed "$texture" paint data/meshes/cow.off --prompt "a cow" -o "full-load-$dtype" \
      --stop-after 0 --dtype "$dtype" --depth-model full/depth --inpaint-model full/inpaint)
    echo "full-size models, $dtype: process wall $load_wall s, CPU $load_cpu s, models $(load_seconds bench.log | tail -1) s"
    : > bench.log
  done
  echo "load after full size: $(uptime)"
fi
