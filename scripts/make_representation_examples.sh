#!/usr/bin/env bash
# Renders one example PNG per motion representation into docs/representations/, from a small
# seeded `motif synth` dataset. Usage: scripts/make_representation_examples.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${1:-build}
MOTIF="$BUILD/cli/motif"
[ -x "$MOTIF" ] || { echo "error: $MOTIF not built (cmake --build $BUILD --target motif)" >&2; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$MOTIF" synth --out "$TMP/synth" --human 13 --robot 13 --seed 4 --frame-size 192 --frames 24
OUT=docs/representations
mkdir -p "$OUT"
DEMO=${DEMO:-human-00002}   # "draw a circle counterclockwise": a loop shows every representation well
for rep in traj raw flow storyboard-2 storyboard-4 storyboard-9; do
  "$MOTIF" render --manifest "$TMP/synth/manifest.json" --root "$TMP/synth" --demo "$DEMO" \
    --representation "$rep" --out "$OUT/$rep.png" --image-size 336
done
grep -A8 "\"id\": \"$DEMO\"" "$TMP/synth/manifest.json" | grep '"motion"' | sed 's/^ */motion of the example: /'
ls -la "$OUT"
