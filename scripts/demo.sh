#!/usr/bin/env bash
# The main job on the embedded default, from a fresh Debian 12 machine:
#   synthetic MotIF-like demos → traj shards → train the demo LLaVA → eval val + test.
# Writes everything under out/demo (replaced on each run). The last line is
#   val: precision P recall R | test: precision P recall R
set -euo pipefail
cd "$(dirname "$0")/.."
MOTIF_BUILD_TARGET=motif scripts/setup.sh  # the binary only; scripts/test.sh builds the tests
MOTIF=build/cli/motif
OUT=${MOTIF_OUT:-out/demo}
HUMAN=${MOTIF_DEMO_HUMAN:-1000}
ROBOT=${MOTIF_DEMO_ROBOT:-1000}
rm -rf "$OUT"
mkdir -p "$OUT"
$MOTIF synth --out "$OUT/data" --human "$HUMAN" --robot "$ROBOT" --seed 1
$MOTIF build-shards --manifest "$OUT/data/manifest.json" --root "$OUT/data" --out "$OUT/shards" \
  --representation traj --negatives 10 --image-size 56
$MOTIF train --config configs/demo.yaml --set data.shards="$OUT/shards" --out "$OUT/run" ${MOTIF_DEMO_SET:-}
summary() {  # split → "precision P recall R"
  $MOTIF eval --run "$OUT/run" --shards "$OUT/shards" --split "$1" --out "$OUT/eval" | tee "$OUT/eval-$1.txt" >&2
  grep '^summary:' "$OUT/eval-$1.txt" | awk '{print "precision " $5 " recall " $7}'
}
VAL=$(summary val)
TEST=$(summary test)
echo "val: $VAL | test: $TEST"
