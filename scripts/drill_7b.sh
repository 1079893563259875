#!/usr/bin/env bash
# The full-size drill (docs/drill-7b.md): every command on a LLaVA-1.5-7B-sized checkpoint that
# `motif init` writes (no real weights needed), measured phase by phase — seconds and peak RSS.
#   init (llava-hf, bf16, 5 GB shards) → inspect → convert → synth + build-shards (336 px, 10
#   negatives) → train 2 steps of one demo group with the MotIF recipe, uninterrupted → the same
#   run killed with SIGKILL during step 2 and resumed → the two adapters byte-identical → score one
#   demo's 11 descriptions → merge (bf16) → score with the merged checkpoint, P(1) within the
#   tolerance of the unmerged scores → bench train,score at full size (GFLOP/s, % of the GEMM peak).
# Prints one table and writes it to DIR/drill.md. Not part of CI: at 7B it needs ~40 GB of disk and
# about an hour on 2 cores.
# Usage: scripts/drill_7b.sh [DIR]                  (default drill-7b/)
#   MOTIF_DRILL_CONFIG   model config (default configs/llava-1.5-7b.yaml; `tiny` checks the script)
#   MOTIF_DRILL_TOKENIZER tokenizer.model (default the real LLaMA one, checkpoints/llama-tokenizer)
#   MOTIF_DRILL_TOLERANCE |ΔP(1)| allowed between merged and unmerged scores (default 0.02)
#   MOTIF_DRILL_IMAGE_SIZE side of the rendered demos (default 336)
#   MOTIF_DRILL_KILL     timed (default) or step (see the kill below)
#   MOTIF_DRILL_BENCH    0 skips the bench phase
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
DIR=$(realpath -m "${1:-drill-7b}")
CONFIG=${MOTIF_DRILL_CONFIG:-configs/llava-1.5-7b.yaml}
TOKENIZER=${MOTIF_DRILL_TOKENIZER:-checkpoints/llama-tokenizer/tokenizer.model}
TOLERANCE=${MOTIF_DRILL_TOLERANCE:-0.02}
IMAGE_SIZE=${MOTIF_DRILL_IMAGE_SIZE:-336}
[ ! -f "$CONFIG" ] || CONFIG=$(realpath "$CONFIG")
[ ! -f "$TOKENIZER" ] || TOKENIZER=$(realpath "$TOKENIZER")

MOTIF_BUILD_TARGET=motif scripts/setup.sh >/dev/null
command -v /usr/bin/time >/dev/null 2>&1 || {
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get install -y -qq --no-install-recommends time >/dev/null
}
M="$ROOT/build/cli/motif"
mkdir -p "$DIR"
LOG="$DIR/drill.log"
: >"$LOG"
ROWS=()

# phase NAME COMMAND...: runs it under GNU time, logging to drill.log; records seconds and peak RSS.
phase() {
  local name=$1; shift
  echo "drill: $name: $*" | tee -a "$LOG" >&2
  /usr/bin/time -f "%e %M" -o "$DIR/.time" "$@" >>"$LOG" 2>&1 || {
    echo "drill: $name failed; see $LOG" >&2; tail -5 "$LOG" >&2; exit 1; }
  read -r seconds kib <"$DIR/.time"
  ROWS+=("$(printf '| %s | %s | %.2f |' "$name" "$seconds" "$(echo "$kib" | awk '{print $1 / 1048576}')")")
}

# The MotIF recipe, 2 steps of one demo group (1 positive + 10 negatives), a checkpoint after each.
TRAIN=("$M" train --config configs/motif-llava-1.5-7b.yaml --set model.weights="$DIR/ckpt"
  --set tokenizer="$TOKENIZER" --set data.shards="$DIR/shards" --set train.batch_mode=groups
  --set train.batch_size=1 --set train.max_steps=2 --set checkpoint.every_steps=1 --set eval.enabled=false
  --set train.log_every=1)

rm -rf "$DIR/hf" "$DIR/ckpt" "$DIR/synth" "$DIR/shards" "$DIR/run-ref" "$DIR/run" "$DIR/merged"
phase init "$M" init --config "$CONFIG" --out "$DIR/hf" --dtype bf16 --seed 0
phase inspect "$M" inspect "$DIR/hf"
grep -E "^total" "$LOG" | tail -1 >&2
phase convert "$M" convert --in "$DIR/hf" --out "$DIR/ckpt" --dtype bf16
phase data bash -c "'$M' synth --out '$DIR/synth' --human 12 --robot 12 --seed 1 --frame-size $IMAGE_SIZE && \
  '$M' build-shards --manifest '$DIR/synth/manifest.json' --root '$DIR/synth' --out '$DIR/shards' \
  --negatives 10 --image-size $IMAGE_SIZE"
MOTIF_FAULT_TRACE=1 phase "train 2 steps" "${TRAIN[@]}" --out "$DIR/run-ref"

# The same run, killed with SIGKILL during step 2, then resumed. timed (default): a third of step
# 1's time after step 1's checkpoint is complete; step: at the fault point after step 2's compute,
# before anything of it is written (MOTIF_KILL_AT, for models whose steps are too quick to time).
echo "drill: train, killed during step 2 (${MOTIF_DRILL_KILL:-timed})" | tee -a "$LOG" >&2
if [ "${MOTIF_DRILL_KILL:-timed}" = step ]; then
  point=$(grep -o 'fault point [0-9]*: training step done' "$LOG" | sed -n 2p | grep -o '[0-9]*' | head -1)
  MOTIF_KILL_AT=$point "${TRAIN[@]}" --out "$DIR/run" >>"$LOG" 2>&1 && {
    echo "drill: the run was not killed at fault point $point" >&2; exit 1; } || true
else
  start=$(date +%s.%N)
  "${TRAIN[@]}" --out "$DIR/run" >>"$LOG" 2>&1 &
  pid=$!
  while [ ! -f "$DIR/run/checkpoints/step-0000001/.motif-output" ]; do
    kill -0 $pid 2>/dev/null || { echo "drill: train ended before its first checkpoint; see $LOG" >&2; exit 1; }
    sleep 0.5
  done
  sleep "$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {print (b - a) / 3}')"  # a third into step 2
  kill -9 $pid 2>/dev/null && wait $pid 2>/dev/null || true
fi
[ ! -f "$DIR/run/adapter/adapter_model.safetensors" ] || {
  echo "drill: the kill came after step 2 ended (MOTIF_DRILL_KILL=step kills at a fault point)" >&2; exit 1; }
phase "train --resume" "$M" train --resume "$DIR/run"
cmp "$DIR/run/adapter/adapter_model.safetensors" "$DIR/run-ref/adapter/adapter_model.safetensors"
echo "drill: resumed adapter is byte-identical to the uninterrupted run's" | tee -a "$LOG" >&2

# One demo's 11 descriptions: its own (the manifest's first entry) and 10 others.
DEMO="$DIR/synth/demos/$(grep -o '"id": *"[^"]*"' "$DIR/synth/manifest.json" | head -1 | sed 's/.*: *"\(.*\)"/\1/')"
TASK=$(grep -o '"task": *"[^"]*"' "$DIR/synth/manifest.json" | head -1 | sed 's/.*: *"\(.*\)"/\1/')
OWN=$(grep -o '"motion": *"[^"]*"' "$DIR/synth/manifest.json" | head -1 | sed 's/.*: *"\(.*\)"/\1/')
mapfile -t MOTIONS < <(echo "$OWN"; grep -o '"motion": *"[^"]*"' "$DIR/synth/manifest.json" | sed 's/.*: *"\(.*\)"/\1/' |
  sort -u | grep -v -x -F "$OWN" | head -10)
[ ${#MOTIONS[@]} = 11 ] || { echo "drill: the synthetic data has fewer than 11 distinct motions" >&2; exit 1; }
MOTION_ARGS=()
for m in "${MOTIONS[@]}"; do MOTION_ARGS+=(--motion "$m"); done
phase "score 11" "$M" score --run "$DIR/run" --demo "$DEMO" --task "$TASK" "${MOTION_ARGS[@]}"
grep -E '^\| ' "$LOG" | grep -v -E '^\| (motion|---)' | tail -${#MOTIONS[@]} | awk -F'|' '{print $3}' >"$DIR/p1_adapter.txt"
phase merge "$M" merge --model "$DIR/ckpt" --adapter "$DIR/run/adapter" --out "$DIR/merged" --dtype bf16
phase "score 11, merged" "$M" score --model "$DIR/merged" --tokenizer "$TOKENIZER" --demo "$DEMO" \
  --system-prompt curious_user --question motif --task "$TASK" "${MOTION_ARGS[@]}" --image-size "$IMAGE_SIZE"
grep -E '^\| ' "$LOG" | grep -v -E '^\| (motion|---)' | tail -${#MOTIONS[@]} | awk -F'|' '{print $3}' >"$DIR/p1_merged.txt"
MAX_DIFF=$(paste "$DIR/p1_adapter.txt" "$DIR/p1_merged.txt" | awk '{d = $1 - $2; if (d < 0) d = -d; if (d > m) m = d} END {printf "%.4f", m}')
echo "drill: merged vs unmerged P(1): max |difference| $MAX_DIFF (tolerance $TOLERANCE)" | tee -a "$LOG" >&2

if [ "${MOTIF_DRILL_BENCH:-1}" != 0 ]; then
  phase "bench train,score" "$M" bench --config configs/bench/7b-4layers.yaml --mode train,score --steps 1 \
    --set model.config="$CONFIG"
fi

{
  echo "Drill on $(date -u +%F), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores;"
  echo "config $CONFIG; \`scripts/drill_7b.sh $*\`"
  echo
  echo "| phase | seconds | peak RSS (GiB) |"
  echo "|---|---:|---:|"
  printf '%s\n' "${ROWS[@]}"
  echo
  echo "resume after SIGKILL in step 2: adapter byte-identical; merged vs unmerged P(1): max |Δ| $MAX_DIFF (tolerance $TOLERANCE)"
} | tee "$DIR/drill.md"
awk -v d="$MAX_DIFF" -v t="$TOLERANCE" 'BEGIN {exit !(d <= t)}' || { echo "drill: merged scores outside the tolerance" >&2; exit 1; }
