#!/bin/sh
# Training memory and step time at full size (issue 23; docs/PERFORMANCE.md "Training"):
# `texture learn` with full-size SD2-depth random weights, bf16 autocast, from the bundled
# textured vase and from four generated photos (RGBA: the alpha is the object mask), side by
# side in one run:
#   the reference's optimizer (--optimizer adamw, float32 moments) with gradient checkpointing,
#   the default (8-bit moments, bf16 gradients) with and without gradient checkpointing.
# Each under /usr/bin/time -v (peak RSS), with `uptime` before and after (the machine may be
# shared). The progress lines give each step's end time: step k's time is the difference.
# Needs about 19 GB of memory (the reference rows), 3 GB of disk in WORK for the model and
# 5-11 GB per concept (each removed after its row), python3 with Pillow (python3-pil).
#   bench/learn_memory.sh BUILD_DIR WORK_DIR
set -eu
build=${1:?usage: bench/learn_memory.sh BUILD_DIR WORK_DIR}
work=${2:?usage: bench/learn_memory.sh BUILD_DIR WORK_DIR}
texture="$build/texture"
repo=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$work/photo-set"
[ -f "$work/sd2d/model_index.json" ] || "$texture" make-tiny-model --kind depth --full-size "$work/sd2d"
python3 - "$work/photo-set" <<'EOF'
import random, sys
from PIL import Image, ImageDraw
random.seed(1)
for i in range(4):  # a cut-out object of random coloured discs, 512 px
    im = Image.new("RGBA", (512, 512), (0, 0, 0, 0))
    d = ImageDraw.Draw(im)
    for _ in range(300):
        x, y, r = random.randint(100, 412), random.randint(100, 412), random.randint(5, 30)
        d.ellipse([x - r, y - r, x + r, y + r], fill=(random.randint(0, 255), random.randint(0, 255),
                                                      random.randint(0, 255), 255))
    im.save(f"{sys.argv[1]}/p{i}.png")
EOF
export OMP_WAIT_POLICY=PASSIVE

run() {  # NAME SOURCE ARGS...
  name=$1
  shift
  out="$work/concept-$name"
  rm -rf "$out"
  echo "== $name: $*" | tee "$work/$name.log"
  uptime | tee -a "$work/$name.log"
  /usr/bin/time -v "$texture" learn "$@" -o "$out" --depth-model "$work/sd2d" --checkpoint-every 0 \
    --dtype bf16 2>>"$work/$name.log" >/dev/null
  uptime | tee -a "$work/$name.log"
  grep -E "^learn:|^error|Elapsed|Maximum resident" "$work/$name.log"
  rm -rf "$out"
}

mesh="$repo/examples/vase.obj"
photos="--images $work/photo-set"
run mesh-adamw-ckpt "$mesh" --steps 4 --gradient-checkpointing --optimizer adamw
run mesh-ckpt "$mesh" --steps 6 --gradient-checkpointing
run mesh "$mesh" --steps 6
# shellcheck disable=SC2086
run photos-adamw-ckpt $photos --steps 4 --gradient-checkpointing --optimizer adamw
# shellcheck disable=SC2086
run photos-ckpt $photos --steps 6 --gradient-checkpointing
# shellcheck disable=SC2086
run photos $photos --steps 6
