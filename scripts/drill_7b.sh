#!/usr/bin/env bash
# The full-size drill (docs/drill-7b.md): every command on a LLaVA-1.5-7B-sized checkpoint that
# `motif init` writes (no real weights needed), measured phase by phase — seconds and peak RSS.
#   init (llava-hf, bf16, 5 GB shards) → inspect → convert → synth + build-shards (336 px, 10
#   negatives from the whole pool, so every group is 1 positive + 10 negatives) → cache-features
#   (the frozen tower once per image) → train 2 steps of one demo group with the MotIF recipe, uninterrupted → the same
#   run killed with SIGKILL during step 2 and resumed → the two adapters byte-identical → score one
#   demo's 11 descriptions → merge (bf16) → score with the merged checkpoint, P(1) within the
#   tolerance of the unmerged scores → score again with the opt-in bf16 LoRA branch (--lora-dtype
#   bf16), P(1) within the same tolerance → bench train,score at full size (GFLOP/s, % of the GEMM peak).
# Prints one table and writes it to DIR/drill.md. Not part of CI: at 7B it needs ~40 GB of disk and
# about an hour on 2 cores.
# Usage: scripts/drill_7b.sh [DIR]                  (default drill-7b/)
#   MOTIF_DRILL_CONFIG   model config (default configs/llava-1.5-7b.yaml; `tiny` checks the script)
#   MOTIF_DRILL_TOKENIZER tokenizer.model (default the real LLaMA one, checkpoints/llama-tokenizer)
#   MOTIF_DRILL_TOLERANCE |ΔP(1)| allowed between merged and unmerged scores, and between the bf16
#                        and fp32 LoRA branch (default 0.02)
#   MOTIF_DRILL_IMAGE_SIZE side of the rendered demos (default 336)
#   MOTIF_DRILL_KILL     timed (default) or step (see the kill below)
#   MOTIF_DRILL_BENCH    0 skips the bench phase
#   MOTIF_DRILL_DISK_GB  free disk the drill needs in DIR before it starts at init (default 64 for
#                        the 7B config, 0 for others): what it writes, DIR's earlier drill counted as free
#   MOTIF_DRILL_FROM     start at this phase of an earlier drill in DIR (init inspect convert data
#                        features train kill resume score score-bf16-lora merge score-merged bench), keeping its
#                        earlier rows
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
ROWS="$DIR/.rows"  # one table row per phase run, kept for a later MOTIF_DRILL_FROM
PHASES=(init inspect convert data features train kill resume score score-bf16-lora merge score-merged bench)
FROM=${MOTIF_DRILL_FROM:-init}
printf '%s\n' "${PHASES[@]}" | grep -q -x -F "$FROM" || {
  echo "drill: MOTIF_DRILL_FROM=$FROM is not a phase (${PHASES[*]})" >&2; exit 2; }
if [ "$FROM" = init ]; then
  : >"$LOG"; : >"$ROWS"
else
  [ -f "$ROWS" ] || { echo "drill: $DIR holds no earlier drill to continue" >&2; exit 2; }
  # Keep the rows of the phases before FROM.
  keep=$(printf '%s\n' "${PHASES[@]}" | sed "/^$FROM\$/,\$d")
  grep -F -f <(printf '| %s |\n' $keep) "$ROWS" >"$ROWS.kept" || true
  mv "$ROWS.kept" "$ROWS"
fi
# Disk, checked before hours of work: at 7B the drill writes three 14 GB checkpoints (hf, ckpt,
# merged) and two runs of ~11 GB (each keeps the optimizer state of its two checkpoints).
DEFAULT_DISK_GB=0
[ "$CONFIG" != "$(realpath -m configs/llava-1.5-7b.yaml)" ] || DEFAULT_DISK_GB=64
NEED_GB=${MOTIF_DRILL_DISK_GB:-$DEFAULT_DISK_GB}
if [ "$FROM" = init ] && [ "$NEED_GB" -gt 0 ]; then
  free_kb=$(df -Pk "$DIR" | awk 'NR == 2 {print $4}')
  earlier_kb=$(du -sk "$DIR" | cut -f1)  # the phases replace an earlier drill's outputs
  have_gb=$(( (free_kb + earlier_kb) / 1048576 ))
  [ "$have_gb" -ge "$NEED_GB" ] || {
    echo "drill: $DIR has $have_gb GB free (its earlier drill included); the drill writes ~$NEED_GB GB" \
      "— free some space, choose another DIR, or set MOTIF_DRILL_DISK_GB" >&2; exit 2; }
fi
STARTED=0
# due KEY: true once the drill has reached FROM (every phase from there on runs).
due() { [ "$1" = "$FROM" ] && STARTED=1; [ "$STARTED" = 1 ]; }

# phase KEY NAME COMMAND...: runs it under GNU time, logging to drill.log; records seconds and peak RSS.
phase() {
  local key=$1 name=$2; shift 2
  echo "drill: $name: $*" | tee -a "$LOG" >&2
  /usr/bin/time -f "%e %M" -o "$DIR/.time" "$@" >>"$LOG" 2>&1 || {
    echo "drill: $name failed; see $LOG" >&2; tail -5 "$LOG" >&2; exit 1; }
  read -r seconds kib <"$DIR/.time"
  printf '| %s | %s | %s | %.2f |\n' "$key" "$name" "$seconds" "$(echo "$kib" | awk '{print $1 / 1048576}')" >>"$ROWS"
}

# The MotIF recipe, 2 steps of one demo group (1 positive + 10 negatives), a checkpoint after each.
TRAIN=("$M" train --config configs/motif-llava-1.5-7b.yaml --set model.weights="$DIR/ckpt"
  --set tokenizer="$TOKENIZER" --set data.shards="$DIR/shards" --set train.batch_mode=groups
  --set train.batch_size=1 --set train.max_steps=2 --set checkpoint.every_steps=1 --set eval.enabled=false
  --set train.log_every=1)

if due init; then
  rm -rf "$DIR/hf" "$DIR/ckpt" "$DIR/synth" "$DIR/shards" "$DIR/run-ref" "$DIR/run" "$DIR/merged"
  phase init init "$M" init --config "$CONFIG" --out "$DIR/hf" --dtype bf16 --seed 0
fi
if due inspect; then
  phase inspect inspect "$M" inspect "$DIR/hf"
  grep -E "^total" "$LOG" | tail -1 >&2
fi
due convert && phase convert convert "$M" convert --in "$DIR/hf" --out "$DIR/ckpt" --dtype bf16 --force
if due data; then
  phase data data bash -c "'$M' synth --out '$DIR/synth' --human 12 --robot 12 --seed 1 --frame-size $IMAGE_SIZE \
    --force && '$M' build-shards --manifest '$DIR/synth/manifest.json' --root '$DIR/synth' --out '$DIR/shards' \
    --negatives 10 --negative-pool all --image-size $IMAGE_SIZE --force"
fi
# The frozen tower's features, once per image (docs/training.md#feature-cache-motif-cache-features):
# the runs below use them (data.use_feature_cache auto), so training never runs or maps the tower.
due features && phase features cache-features "$M" cache-features --shards "$DIR/shards" \
  --config configs/motif-llava-1.5-7b.yaml --set model.weights="$DIR/ckpt" --set tokenizer="$TOKENIZER"
if due train; then
  rm -rf "$DIR/run-ref"
  MOTIF_FAULT_TRACE=1 phase train "train 2 steps" "${TRAIN[@]}" --out "$DIR/run-ref"
fi

# The same run, killed with SIGKILL during step 2, then resumed. timed (default): a third of step
# 1's time after step 1's checkpoint is complete; step: at the fault point after step 2's compute,
# before anything of it is written (MOTIF_KILL_AT, for models whose steps are too quick to time).
if due kill; then
  rm -rf "$DIR/run"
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
fi
due resume && phase resume "train --resume" "$M" train --resume "$DIR/run"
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
# scores FILE: "P(1) logit-difference" of each motion of the last score table in the log.
scores() { grep -E '^\| ' "$LOG" | grep -v -E '^\| (motion|---)' | tail -${#MOTIONS[@]} | awk -F'|' '{print $3, $4}' >"$1"; }
if due score; then
  phase score "score 11" "$M" score --run "$DIR/run" --demo "$DEMO" --task "$TASK" "${MOTION_ARGS[@]}"
  scores "$DIR/scores_adapter.txt"
fi
if due score-bf16-lora; then
  phase score-bf16-lora "score 11, bf16 LoRA branch" "$M" score --run "$DIR/run" --demo "$DEMO" --task "$TASK" \
    "${MOTION_ARGS[@]}" --lora-dtype bf16
  scores "$DIR/scores_bf16_lora.txt"
fi
due merge && phase merge merge "$M" merge --model "$DIR/ckpt" --adapter "$DIR/run/adapter" --out "$DIR/merged" \
  --dtype bf16 --force
if due score-merged; then
  phase score-merged "score 11, merged" "$M" score --model "$DIR/merged" --tokenizer "$TOKENIZER" --demo "$DEMO" \
    --system-prompt curious_user --question motif --task "$TASK" "${MOTION_ARGS[@]}" --image-size "$IMAGE_SIZE" \
    --dtype bf16
  scores "$DIR/scores_merged.txt"
fi
# max_difference FILE COLUMN: the largest |unmerged − FILE's| of that column (1 P(1), 2 logit difference).
max_difference() {
  paste -d' ' "$DIR/scores_adapter.txt" "$1" |
    awk -v c="$2" '{d = $c - $(c + 2); if (d < 0) d = -d; if (d > m) m = d} END {printf "%.4f", m}'
}
MAX_DIFF=$(max_difference "$DIR/scores_merged.txt" 1)
MAX_LOGIT_DIFF=$(max_difference "$DIR/scores_merged.txt" 2)
BF16_LORA_DIFF=$(max_difference "$DIR/scores_bf16_lora.txt" 1)
BF16_LORA_LOGIT_DIFF=$(max_difference "$DIR/scores_bf16_lora.txt" 2)
# The logit difference is reported, not bounded: a bf16 merge rounds W + scaling·B·A once, and an
# update below half a bf16 step of W (two steps of training) is rounded away (docs/drill-7b.md).
echo "drill: merged vs unmerged: max |ΔP(1)| $MAX_DIFF (tolerance $TOLERANCE), max |Δ logit difference| \
$MAX_LOGIT_DIFF" | tee -a "$LOG" >&2
echo "drill: bf16 vs fp32 LoRA branch: max |ΔP(1)| $BF16_LORA_DIFF, max |Δ logit difference| $BF16_LORA_LOGIT_DIFF" |
  tee -a "$LOG" >&2

# Speed at the full shape, on the drill's own checkpoint (mapped bf16): one run per mode, so each
# holds one model; the fp32 deviation step is skipped (an fp32 copy of 7B does not fit). Scoring
# takes two steps (two peak windows: one window moves the share by a few points), training one.
if [ "${MOTIF_DRILL_BENCH:-1}" != 0 ] && due bench; then
  : >"$DIR/bench.txt"
  # train, score, then training with the opt-in bf16 LoRA products (train.bf16_lora).
  for variant in "train f32" "score f32" "train bf16"; do
    read -r mode lora <<<"$variant"
    before=$(wc -l <"$LOG")
    steps=1
    [ "$mode" = score ] && steps=2
    name="bench $mode"
    [ "$lora" = f32 ] || name="bench $mode, bf16 LoRA"
    phase bench "$name" "$M" bench --config configs/bench/7b-4layers.yaml --mode $mode --steps $steps \
      --lora-dtype $lora --no-bf16-deviation --set model.weights="$DIR/ckpt" \
      --set model.config="$DIR/ckpt/config.json" --set model.dtype=bf16
    tail -n +$((before + 1)) "$LOG" | grep -v -E '^(info|warning):' >>"$DIR/bench.txt"
  done
fi

{
  echo "Drill on $(date -u +%F), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ //'), $(nproc) cores;"
  echo "config $CONFIG; \`scripts/drill_7b.sh $*\`"
  echo
  echo "| phase | seconds | peak RSS (GiB) |"
  echo "|---|---:|---:|"
  cut -d'|' -f3- "$ROWS" | sed 's/^/|/'
  echo
  # The bench's speed lines: GFLOP/s and % of the GEMM peak measured in the same run.
  if [ -f "$DIR/bench.txt" ]; then grep -E 'peak|achieved|samples/s|^motif bench' "$DIR/bench.txt" | sed 's/^/    /'; echo; fi
  echo "resume after SIGKILL in step 2: adapter byte-identical; merged vs unmerged: max |ΔP(1)| $MAX_DIFF" \
    "(tolerance $TOLERANCE), max |Δ logit difference| $MAX_LOGIT_DIFF; bf16 vs fp32 LoRA branch: max |ΔP(1)|" \
    "$BF16_LORA_DIFF, max |Δ logit difference| $BF16_LORA_LOGIT_DIFF"
} | tee "$DIR/drill.md"
awk -v d="$MAX_DIFF" -v t="$TOLERANCE" 'BEGIN {exit !(d <= t)}' ||
  { echo "drill: merged scores outside the tolerance" >&2; exit 1; }
awk -v d="$BF16_LORA_DIFF" -v t="$TOLERANCE" 'BEGIN {exit !(d <= t)}' ||
  { echo "drill: bf16 LoRA branch scores outside the tolerance" >&2; exit 1; }
