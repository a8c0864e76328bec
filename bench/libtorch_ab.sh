#!/usr/bin/env bash
# Two builds side by side, alternated (A B A B ...) so that both see the same machine load:
# by default build/ (Debian's libtorch 1.13) against build-torch2/ (pip's libtorch 2.x).
#   bench/libtorch_ab.sh OUT [BUILD_A BUILD_B]
#   TEXTURE_AB_ROUNDS=2         rounds (each runs A then B)
#   TEXTURE_AB_PARTS="unet2 unet1 view"   unet2 / unet1: `texture bench unet` with 2 / 1
#                               threads; view: one painting view of CGAL's cow (`paint --stop-after 1`,
#                               DPM-Solver++ 20); each under /usr/bin/time
#   TEXTURE_AB_DTYPE=bf16       the dtype of both (fp32 on CPUs without native bf16, e.g. AVX2 only)
# The models are full-size random weights (`make-tiny-model --full-size`, written once into OUT/models
# by BUILD_A): loading them takes seconds, where `bench --full-size` spends ~45 cpu-s on random init.
# Each result goes to OUT/PART.BUILD.ROUND.{json,log} with `uptime` before it; OUT/summary.tsv has one
# line per run: part, build, round, wall s, cpu s (user + sys of the process), load before / after.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:?usage: bench/libtorch_ab.sh OUT [BUILD_A BUILD_B]}"
builds=("${2:-$here/build}" "${3:-$here/build-torch2}")
rounds="${TEXTURE_AB_ROUNDS:-2}"
dtype="${TEXTURE_AB_DTYPE:-bf16}"
parts="${TEXTURE_AB_PARTS:-unet2 unet1 view}"
for b in "${builds[@]}"; do [ -x "$b/texture" ] || { echo "libtorch_ab: $b/texture: not built" >&2; exit 1; }; done
mkdir -p "$out"
summary="$out/summary.tsv"
[ -f "$summary" ] || printf 'part\tbuild\tround\twall_s\tcpu_s\tload_before\tload_after\n' >"$summary"
load() { cut -d' ' -f1 /proc/loadavg; }

models="$out/models"
kinds=depth
[[ " $parts " == *" view "* ]] && kinds="depth inpaint"
for kind in $kinds; do
  [ -f "$models/$kind/model_index.json" ] || "${builds[0]}/texture" make-tiny-model --kind "$kind" --full-size "$models/$kind"
done
if [[ " $parts " == *" view "* ]]; then
  mkdir -p "$out/meshes"
  [ -f "$out/meshes/cow.off" ] ||
    tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$out/meshes" --strip-components=2 data/meshes/cow.off
fi

run_part() {  # PART BUILD_INDEX ROUND
  local part="$1" b="${builds[$2]}" tag="$1.$(basename "${builds[$2]}").$3" l0 t0 wall cpu
  l0="$(load)"
  uptime >"$out/$tag.log"
  t0="$(date +%s.%N)"
  case "$part" in
    unet2 | unet1)
      /usr/bin/time -f 'time: %e s wall, %U user, %S sys, %M KiB' "$b/texture" bench unet --model "$models/depth" \
        --dtype "$dtype" --threads "${part#unet}" --repeat "${TEXTURE_AB_REPEAT:-2}" --json >"$out/$tag.json" 2>>"$out/$tag.log" ;;
    view)
      rm -rf "$out/$tag.run"
      /usr/bin/time -f 'time: %e s wall, %U user, %S sys, %M KiB' "$b/texture" paint "$out/meshes/cow.off" \
        -o "$out/$tag.run" --prompt "a photo of a spotted cow" --depth-model "$models/depth" \
        --inpaint-model "$models/inpaint" --dtype "$dtype" --scheduler dpmsolver++ --steps 20 --stop-after 1 \
        >>"$out/$tag.log" 2>&1 ;;
    *) echo "libtorch_ab: unknown part $part" >&2; exit 1 ;;
  esac
  wall="$(echo "$(date +%s.%N) - $t0" | bc)"
  cpu="$(sed -n 's/^time: .* wall, \([0-9.]*\) user, \([0-9.]*\) sys.*/\1 + \2/p' "$out/$tag.log" | tail -1 | bc)"
  uptime >>"$out/$tag.log"
  printf '%s\t%s\t%s\t%.1f\t%.1f\t%s\t%s\n' "$part" "$(basename "$b")" "$3" "$wall" "$cpu" "$l0" "$(load)" | tee -a "$summary"
}

for part in $parts; do
  for r in $(seq 1 "$rounds"); do
    run_part "$part" 0 "$r"
    run_part "$part" 1 "$r"
  done
done
